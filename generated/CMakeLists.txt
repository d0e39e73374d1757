# GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
# Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
# Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
# The generated controller as a CMake package.  Targets (with their include
# directories and -lm): ehb::controller (double), ehb::controller_f32 (single
# precision, for an FPU without double), ehb::simulate (closed-loop runs, both).
# Use it three ways: add_subdirectory(this folder); or cmake --install it and
# find_package(ehb 0.2.0) (exported targets); or pkg-config (ehb.pc, ehb_f32.pc),
# which are relocatable: `cmake --install build --prefix P` works for any P.
# -DEHB_WERROR=ON treats the library's own warnings as errors (off by default, so
# that a newer compiler's new warnings never break a consumer's build).
cmake_minimum_required(VERSION 3.13)
project(ehb_controller VERSION 0.2.0 LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
option(EHB_WERROR "treat warnings in the generated sources as errors" OFF)

find_library(MATH_LIBRARY m)
set(EHB_HEADERS ehb_controller.h ehb_controller_f32.h ehb_params.h ehb_api.h ehb_simulate.h)

function(ehb_library name)
  add_library(${name} ${ARGN})
  add_library(ehb::${name} ALIAS ${name})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/ehb>)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${name} PRIVATE -pedantic -Wall -Wextra $<$<BOOL:${EHB_WERROR}>:-Werror>)
  endif()
  if(MATH_LIBRARY)
    target_link_libraries(${name} PUBLIC ${MATH_LIBRARY})
  endif()
endfunction()

ehb_library(controller ehb_controller.c ehb_api.c ehb_digest.c)
ehb_library(controller_f32 ehb_controller_f32.c ehb_api_f32.c ehb_digest.c)
ehb_library(simulate ehb_simulate.c)
target_link_libraries(simulate PUBLIC controller controller_f32)
set_target_properties(controller PROPERTIES OUTPUT_NAME ehb_controller)
set_target_properties(controller_f32 PROPERTIES OUTPUT_NAME ehb_controller_f32)
set_target_properties(simulate PROPERTIES OUTPUT_NAME ehb_simulate)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  add_executable(example_main example_main.c)
  target_link_libraries(example_main simulate)
endif()

install(TARGETS controller controller_f32 simulate EXPORT ehbTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ehb)
install(FILES ${EHB_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ehb)
install(EXPORT ehbTargets NAMESPACE ehb:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ehb)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/ehbConfig.cmake
     "include(\"\${CMAKE_CURRENT_LIST_DIR}/ehbTargets.cmake\")\n")
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ehbConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ehbConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/ehbConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ehb)
# the .pc files find the prefix from their own place, whatever --prefix the install gets
file(RELATIVE_PATH EHB_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
string(REGEX REPLACE "/$" "" EHB_PC_TO_PREFIX "${EHB_PC_TO_PREFIX}")
foreach(pc ehb ehb_f32)
  configure_file(${pc}.pc.in ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()
