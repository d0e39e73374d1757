# GENERATED FILE - DO NOT EDIT. Regenerate with `make regen` (ehbfta codegen).
# Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
# Source model: sha256 08c40e69065d77509e59a4144b6c2f27c475b5ead57d54e50801524ece0beb5a.
cmake_minimum_required(VERSION 3.10)
project(ehb_controller C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

set(EHB_SOURCES ehb_controller.c ehb_controller_f32.c ehb_simulate.c)
add_library(ehb_objects OBJECT ${EHB_SOURCES})
set_target_properties(ehb_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(ehb_objects PRIVATE -pedantic -Wall -Wextra -Werror)
endif()

add_library(ehb_static STATIC $<TARGET_OBJECTS:ehb_objects>)
add_library(ehb_shared SHARED $<TARGET_OBJECTS:ehb_objects>)
set_target_properties(ehb_static ehb_shared PROPERTIES OUTPUT_NAME ehb)
find_library(MATH_LIBRARY m)
if(MATH_LIBRARY)
  target_link_libraries(ehb_static PUBLIC ${MATH_LIBRARY})
  target_link_libraries(ehb_shared PUBLIC ${MATH_LIBRARY})
endif()

add_executable(example_main example_main.c)
target_link_libraries(example_main ehb_static)
