cmake_minimum_required(VERSION 3.22)
project(mosaic_mr VERSION 0.1.0 LANGUAGES CXX)

# MOSAIC-MR (Sugimoto, Haruno, Doya, Kawato): the learning architecture as
# plain C++ libraries, the plants, the experiment runners, tests and benchmarks.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MOSAIC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MOSAIC_BUILD_BENCHMARKS "Build the Google Benchmark cases" ON)
option(MOSAIC_NATIVE "Tune for this machine's CPU (-march=native)" OFF)
option(MOSAIC_WITH_CYCLONEDDS "Build the Eclipse Cyclone DDS backend" ON)
option(MOSAIC_WITH_FASTDDS "Build the eProsima Fast DDS backend" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(MOSAIC_NATIVE)
  add_compile_options(-march=native)
endif()

add_subdirectory(bridge)
add_subdirectory(sim)
add_subdirectory(components)

if(MOSAIC_BUILD_TESTS OR MOSAIC_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
