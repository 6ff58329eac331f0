cmake_minimum_required(VERSION 3.20)
project(ijpf VERSION 0.1.0 DESCRIPTION "Inverse-Jacobian particle filter for in-hand manipulation"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IJPF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IJPF_WERROR "Treat warnings as errors in the project's own targets" ON)
option(IJPF_BUILD_TESTS "Build the tests" ON)
option(IJPF_FUZZ "Build the libFuzzer targets (tests/fuzz/; needs clang): the project instrumented for them" OFF)
option(IJPF_ROS "Build the ROS 1 package openhand_node (ros/) where ROS is installed" ON)
option(IJPF_TSAN "Build with ThreadSanitizer (use clang, whose OpenMP runtime TSan understands)" OFF)

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)

# Warnings and sanitizers for the project's own targets (not for imported ones).
add_library(ijpf_options INTERFACE)
target_compile_options(ijpf_options INTERFACE -Wall -Wextra $<$<BOOL:${IJPF_WERROR}>:-Werror>
  # GCC 12 reports Eigen's fixed-size Transform storage as maybe-uninitialized at -O2 and
  # above (a known false positive: the unused last row of an Isometry3d).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
if(IJPF_SANITIZE)
  target_compile_options(ijpf_options INTERFACE -fsanitize=address,undefined
                                                -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(ijpf_options INTERFACE -fsanitize=address,undefined)
endif()
if(IJPF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "IJPF_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  target_compile_options(ijpf_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(ijpf_options INTERFACE -fsanitize=address,undefined)
endif()
if(IJPF_TSAN)
  target_compile_options(ijpf_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(ijpf_options INTERFACE -fsanitize=thread)
endif()
install(TARGETS ijpf_options EXPORT ijpfTargets)

add_subdirectory(filter)
add_subdirectory(control)
add_subdirectory(hal)
add_subdirectory(sim)
add_subdirectory(scenarios)

if(IJPF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IJPF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(IJPF_ROS AND NOT IJPF_FUZZ)
  add_subdirectory(ros)
endif()

# find_package(ijpf) for other projects.
include(CMakePackageConfigHelpers)
install(EXPORT ijpfTargets NAMESPACE ijpf:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ijpf)
configure_package_config_file(cmake/ijpfConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ijpfConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ijpf)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ijpfConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ijpfConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/ijpfConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ijpf)
