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
option(MOSAIC_FUZZ "A clang build of the libFuzzer targets (tests/fuzz) and what they link, with ASan and UBSan" OFF)
option(MOSAIC_WITH_CYCLONEDDS "Build the Eclipse Cyclone DDS backend" ON)
option(MOSAIC_WITH_FASTDDS "Build the eProsima Fast DDS backend" ON)
set(MOSAIC_WITH_ROSIDL AUTO CACHE STRING
    "Build the ROS 2 interface package mosaic_msgs (idl/) with rosidl and the wire-compatibility tests: ON, OFF or AUTO (when rosidl is installed)")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Everything is position-independent (the plug-ins and the framework are shared
# libraries), but nothing relies on replacing one of our functions from another
# library: let the compiler call and inline our own functions directly (the
# same outputs; 0.9% fewer instructions a control step in the library runner,
# 1.2% in the container, tests/bench/instructions_per_step.sh).
add_compile_options(-fno-semantic-interposition)
# The same at link time, for calls between translation units: a shared
# library's (libmosaic_framework.so holds the core, task support and
# framework; each plug-in its component) calls to its own functions bind to
# them directly instead of through the PLT and a GOT load, as the library
# runner's static calls do (README "Speed and memory"). Functions only: data
# (vtables, typeinfo, the in-process registry) keeps one address per process.
string(APPEND CMAKE_SHARED_LINKER_FLAGS " -Wl,-Bsymbolic-functions")
string(APPEND CMAKE_MODULE_LINKER_FLAGS " -Wl,-Bsymbolic-functions")
if(MOSAIC_NATIVE)
  add_compile_options(-march=native)
endif()
if(MOSAIC_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# mosaic_msgs, the ROS 2 interface package in idl/, is an ament package of its
# own: built by rosidl as an external project (Debian's /usr/bin/python3, never
# a virtualenv or pyenv on PATH), installed under build/mosaic_msgs/install.
find_file(MOSAIC_ROSIDL_CMAKE rosidl_cmakeConfig.cmake PATHS /usr/share/rosidl_cmake/cmake NO_DEFAULT_PATH)
if(MOSAIC_WITH_ROSIDL STREQUAL "AUTO")
  set(MOSAIC_ROSIDL_ENABLED ${MOSAIC_ROSIDL_CMAKE})
elseif(MOSAIC_WITH_ROSIDL)
  if(NOT MOSAIC_ROSIDL_CMAKE)
    message(FATAL_ERROR "MOSAIC_WITH_ROSIDL=ON but rosidl is not installed (apt-get install rosidl-core rosidl-generator-c-cpp "
                        "librosidl-typesupport-introspection-c-cpp-dev ament-cmake python3-catkin-pkg python3-empy)")
  endif()
  set(MOSAIC_ROSIDL_ENABLED ON)
else()
  set(MOSAIC_ROSIDL_ENABLED OFF)
endif()
if(MOSAIC_ROSIDL_ENABLED)
  include(ExternalProject)
  set(MOSAIC_MSGS_INSTALL ${CMAKE_BINARY_DIR}/mosaic_msgs/install)
  set(MOSAIC_CLEAN_ENV ${CMAKE_COMMAND} -E env PATH=/usr/sbin:/usr/bin:/sbin:/bin --unset=PYTHONPATH --unset=VIRTUAL_ENV)
  ExternalProject_Add(mosaic_msgs_rosidl
    SOURCE_DIR ${PROJECT_SOURCE_DIR}/idl
    BINARY_DIR ${CMAKE_BINARY_DIR}/mosaic_msgs/build
    INSTALL_DIR ${MOSAIC_MSGS_INSTALL}
    CMAKE_COMMAND ${MOSAIC_CLEAN_ENV} ${CMAKE_COMMAND}
    CMAKE_ARGS -DCMAKE_INSTALL_PREFIX=<INSTALL_DIR> -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=/usr/bin/python3
               -DBUILD_TESTING=OFF
    BUILD_COMMAND ${MOSAIC_CLEAN_ENV} ${CMAKE_COMMAND} --build <BINARY_DIR>
    INSTALL_COMMAND ${MOSAIC_CLEAN_ENV} ${CMAKE_COMMAND} --build <BINARY_DIR> --target install
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${MOSAIC_MSGS_INSTALL}/lib/libmosaic_msgs__rosidl_typesupport_introspection_cpp.so
    LOG_CONFIGURE ON LOG_BUILD ON LOG_INSTALL ON LOG_OUTPUT_ON_FAILURE ON)
  add_library(mosaic_msgs_introspection_cpp SHARED IMPORTED GLOBAL)
  file(MAKE_DIRECTORY ${MOSAIC_MSGS_INSTALL}/include/mosaic_msgs)
  set_target_properties(mosaic_msgs_introspection_cpp PROPERTIES
    IMPORTED_LOCATION ${MOSAIC_MSGS_INSTALL}/lib/libmosaic_msgs__rosidl_typesupport_introspection_cpp.so
    INTERFACE_INCLUDE_DIRECTORIES "${MOSAIC_MSGS_INSTALL}/include/mosaic_msgs;/usr/include/rosidl_runtime_cpp;/usr/include/rosidl_runtime_c;/usr/include/rosidl_typesupport_interface;/usr/include/rosidl_typesupport_introspection_cpp;/usr/include/rosidl_typesupport_introspection_c")
  add_dependencies(mosaic_msgs_introspection_cpp mosaic_msgs_rosidl)
endif()

add_subdirectory(bridge)
add_subdirectory(components)
add_subdirectory(sim)
if(MOSAIC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(MOSAIC_BUILD_TESTS OR MOSAIC_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The plug-in manifest (components/framework/plugin_manifest.hpp), written
# after every directory has declared its plug-ins.
get_property(MOSAIC_MANIFEST_LINES GLOBAL PROPERTY MOSAIC_MANIFEST_LINES)
list(SORT MOSAIC_MANIFEST_LINES)
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/lib/mosaic_components.manifest
     CONTENT "# kind name library: the plug-ins of this build (written by CMake)\n$<JOIN:${MOSAIC_MANIFEST_LINES},\n>\n")
