# The libFuzzer targets (README "Tests", Fuzzing). Built only in a clang build
# configured with -DMOSAIC_FUZZ=ON (tests/fuzz/ctest.cmake makes it in
# build/fuzz and runs them from the main build's ctest); everything these
# targets link is compiled with the sanitizers and the fuzzer's coverage.
#   fuzz_<loader>   the YAML loaders: experiment files, launch file, QoS file
#   fuzz_wire_<vendor>  every message type's decoder, then the input checks
#   fuzz_journal    a learner's input journal as a rejoin replays it (framework/journal.hpp)
#   mosaic_fuzz_corpus  --write-corpus DIR: the wire targets' seed samples
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOSAIC_FUZZ=ON needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
endif()

add_library(mosaic_fuzz_point_mass STATIC ${PROJECT_SOURCE_DIR}/tests/tasks/point_mass/point_mass.cpp)
target_include_directories(mosaic_fuzz_point_mass PUBLIC ${PROJECT_SOURCE_DIR}/tests/tasks/point_mass)
target_link_libraries(mosaic_fuzz_point_mass PUBLIC mosaic_task_support)

set(MOSAIC_FUZZ_TARGETS)
function(mosaic_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE MOSAIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set(MOSAIC_FUZZ_TARGETS ${MOSAIC_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()

mosaic_fuzz_target(pendulum_config mosaic_task_pendulum)
mosaic_fuzz_target(walker_config mosaic_task_walker)
mosaic_fuzz_target(point_mass_config mosaic_fuzz_point_mass)
mosaic_fuzz_target(launch_file mosaic_framework)
mosaic_fuzz_target(qos_file mosaic_framework)
mosaic_fuzz_target(journal mosaic_framework)
mosaic_fuzz_target(wire_fastdds mosaic_bridge_wire mosaic_framework)
mosaic_fuzz_target(wire_cyclonedds mosaic_bridge_wire mosaic_framework)

add_executable(mosaic_fuzz_corpus write_corpus.cpp)
target_link_libraries(mosaic_fuzz_corpus PRIVATE mosaic_bridge_wire mosaic_framework)

add_custom_target(mosaic_fuzz_targets DEPENDS ${MOSAIC_FUZZ_TARGETS} mosaic_fuzz_corpus)
