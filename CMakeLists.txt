cmake_minimum_required(VERSION 3.25)
project(cdnc VERSION 0.1.0 DESCRIPTION "Cognitive dynamic neural controller: simulation, tuning service and live dashboard" LANGUAGES CXX)

option(CDNC_BUILD_SERVER "Build cdnc-server (needs cpp-httplib and spdlog)" ON)
option(CDNC_BUILD_TESTS "Build the unit, endpoint, browser and container tests" ON)
option(CDNC_BUILD_BENCH "Build the benchmark program" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_EXTENSIONS OFF)

# Warnings travel with an INTERFACE target rather than global flags.
add_library(cdnc_warnings INTERFACE)
target_compile_options(cdnc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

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
