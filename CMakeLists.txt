cmake_minimum_required(VERSION 3.25)
project(cdnc VERSION 0.1.0 DESCRIPTION "Cognitive dynamic neural controller: simulation, tuning service and live dashboard" LANGUAGES CXX)

option(CDNC_BUILD_SERVER "Build cdnc-server (needs cpp-httplib and spdlog)" ON)
option(CDNC_BUILD_TESTS "Build the unit, endpoint, browser and container tests" ON)
option(CDNC_BUILD_BENCH "Build the benchmark program" ON)
set(CDNC_SANITIZE "" CACHE STRING
    "Build everything with these sanitizers: address,undefined or thread (empty: none)")
option(CDNC_FUZZ "Build the libFuzzer targets (needs clang; tests/fuzz)" OFF)
set(CDNC_FUZZ_SECONDS 60 CACHE STRING "How long the fuzz test runs each target")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_EXTENSIONS OFF)

# Warnings travel with an INTERFACE target rather than global flags.
add_library(cdnc_warnings INTERFACE)
target_compile_options(cdnc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# Sanitizers apply to every target, so that a report anywhere (core, server, tests) fails the
# run; they stop at the first report and exit with a code of their own (tests/CMakeLists.txt).
if(CDNC_SANITIZE)
  add_compile_options(-fsanitize=${CDNC_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${CDNC_SANITIZE})
endif()
if(CDNC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CDNC_FUZZ needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage feedback from the library code the fuzz targets drive.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# MuJoCo 2.2.2 (Debian's libmujoco-dev): engine `mujoco` of the real plant (docs/spec/PLANT.md).
find_package(mujoco REQUIRED)
# Debian's package config names /usr/include/libqhull_r/ among the target's include directories,
# a directory only libqhull-dev provides (libmujoco-dev does not depend on it) and that MuJoCo's
# public headers never include; CMake refuses an imported target with a missing include
# directory, so keep the ones that exist.
get_target_property(_cdnc_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_cdnc_mujoco_existing)
foreach(_dir IN LISTS _cdnc_mujoco_includes)
  if(IS_DIRECTORY "${_dir}")
    list(APPEND _cdnc_mujoco_existing "${_dir}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_cdnc_mujoco_existing}")
# pagmo2 (Debian libpagmo-dev): the optimisers beside the swarm (core/src/tuning/pagmo_search.cpp).
find_package(Pagmo REQUIRED)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(cli)
if(CDNC_BUILD_SERVER)
  add_subdirectory(server)
endif()
if(CDNC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CDNC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
