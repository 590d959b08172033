# The fuzz stage of the main build (README "Tests", Fuzzing): the targets of
# tests/fuzz/CMakeLists.txt are built by clang with ASan, UBSan and libFuzzer
# in a build of their own, build/fuzz (the external project mosaic_fuzz, not
# part of `all`: launch_scripts/mosaic test builds it before ctest), and each
# runs for MOSAIC_FUZZ_SECONDS from its checked-in corpus
# tests/fuzz/corpus/<target>/ as the ctest entry fuzz.<target> (label fuzz),
# which fails on any finding.
set(MOSAIC_FUZZ_TESTS AUTO CACHE STRING
    "Build and run the libFuzzer targets (tests/fuzz) with clang-14 in build/fuzz: ON, OFF or AUTO (when clang-14 and libfuzzer-14-dev are installed)")
set(MOSAIC_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs in ctest")
find_program(MOSAIC_FUZZ_CXX clang++-14)
find_program(MOSAIC_FUZZ_CC clang-14)
file(GLOB MOSAIC_LIBFUZZER /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a)
if(MOSAIC_FUZZ_CXX AND MOSAIC_FUZZ_CC AND MOSAIC_LIBFUZZER)
  set(MOSAIC_FUZZ_FOUND ON)
else()
  set(MOSAIC_FUZZ_FOUND OFF)
endif()
if(MOSAIC_FUZZ_TESTS STREQUAL "AUTO")
  set(MOSAIC_FUZZ_ENABLED ${MOSAIC_FUZZ_FOUND} CACHE INTERNAL "")
elseif(MOSAIC_FUZZ_TESTS)
  if(NOT MOSAIC_FUZZ_FOUND)
    message(FATAL_ERROR "MOSAIC_FUZZ_TESTS=ON but clang-14 or libFuzzer is missing (apt-get install clang-14 libfuzzer-14-dev)")
  endif()
  set(MOSAIC_FUZZ_ENABLED ON CACHE INTERNAL "")
else()
  set(MOSAIC_FUZZ_ENABLED OFF CACHE INTERNAL "")
endif()

if(MOSAIC_FUZZ_ENABLED)
  include(ExternalProject)
  set(MOSAIC_FUZZ_BUILD ${CMAKE_BINARY_DIR}/fuzz)
  # Debug keeps the asserts (Eigen's among them); -O1 keeps the fuzzer fast.
  ExternalProject_Add(mosaic_fuzz
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${MOSAIC_FUZZ_BUILD}
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${MOSAIC_FUZZ_CXX} -DCMAKE_C_COMPILER=${MOSAIC_FUZZ_CC} -DCMAKE_BUILD_TYPE=Debug
               -DCMAKE_CXX_FLAGS=-O1 -DCMAKE_C_FLAGS=-O1 -DMOSAIC_FUZZ=ON -DMOSAIC_BUILD_TESTS=OFF -DMOSAIC_BUILD_BENCHMARKS=OFF
               -DMOSAIC_WITH_ROSIDL=OFF -DMOSAIC_WITH_CYCLONEDDS=${MOSAIC_WITH_CYCLONEDDS} -DMOSAIC_WITH_FASTDDS=${MOSAIC_WITH_FASTDDS}
    BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --target mosaic_fuzz_targets
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON
    EXCLUDE_FROM_ALL ON)
  set(targets pendulum_config walker_config point_mass_config launch_file qos_file journal)
  if(MOSAIC_WITH_FASTDDS)
    list(APPEND targets wire_fastdds)
  endif()
  if(MOSAIC_WITH_CYCLONEDDS)
    list(APPEND targets wire_cyclonedds)
  endif()
  foreach(t ${targets})
    set(dict)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${t}.dict)
      set(dict -dict=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${t}.dict)
    endif()
    add_test(NAME fuzz.${t}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${MOSAIC_FUZZ_BUILD}/bin/fuzz_${t} ${MOSAIC_FUZZ_SECONDS}
                     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t} ${MOSAIC_FUZZ_BUILD}/runs/${t} ${dict})
    math(EXPR timeout "${MOSAIC_FUZZ_SECONDS} + 120")
    # dds_runs: a fuzz target keeps a core busy for its whole time; beside a
    # lock-step run (ctest -j2) it starves that run's processes (a CI run
    # here, with other load on the machine as well, had the Fast DDS
    # shared-memory run reach its 120 s timeout against about 16 s alone).
    set_tests_properties(fuzz.${t} PROPERTIES LABELS fuzz TIMEOUT ${timeout}
                         ENVIRONMENT "TMPDIR=${MOSAIC_FUZZ_BUILD}/runs;UBSAN_OPTIONS=print_stacktrace=1" RESOURCE_LOCK dds_runs)
  endforeach()
endif()
