# A consumer project of the generated C: -DEHB_SOURCE=<folder> takes it in with
# add_subdirectory, else find_package(ehb) finds an installed copy.
cmake_minimum_required(VERSION 3.13)
project(ehb_consumer C CXX)
if(EHB_SOURCE)
  add_subdirectory(${EHB_SOURCE} ehb)
else()
  find_package(ehb ${EHB_VERSION} REQUIRED)  # -DEHB_VERSION=0.2: a version check
endif()
add_executable(consumer_c main.c)
target_link_libraries(consumer_c ehb::controller)
add_executable(consumer_cpp main.cpp)
target_link_libraries(consumer_cpp ehb::controller_f32)
