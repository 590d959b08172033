if(MOSAIC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB MOSAIC_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
  add_executable(mosaic_unit_tests ${MOSAIC_UNIT_TESTS})
  target_link_libraries(mosaic_unit_tests PRIVATE mosaic_task_pendulum mosaic_task_walker mosaic_pendulum_reference mosaic_bridge mosaic_framework GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(mosaic_unit_tests PRIVATE MOSAIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             MOSAIC_PENDULUM_BIN="$<TARGET_FILE:mosaic_pendulum>"
                             MOSAIC_WALKER_BIN="$<TARGET_FILE:mosaic_walker>"
                             MOSAIC_REFERENCE_BIN="$<TARGET_FILE:mosaic_reference>")
  add_dependencies(mosaic_unit_tests mosaic_pendulum mosaic_walker mosaic_reference)
  gtest_discover_tests(mosaic_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

  # Multi-process tests over DDS on loopback (the shipped loopback profile).
  file(GLOB MOSAIC_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
  add_executable(mosaic_integration_tests ${MOSAIC_INTEGRATION_TESTS})
  target_link_libraries(mosaic_integration_tests PRIVATE GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(mosaic_integration_tests PRIVATE MOSAIC_DDS_PROBE="$<TARGET_FILE:mosaic_dds_probe>"
    MOSAIC_LAUNCH_BIN="$<TARGET_FILE:mosaic_launch>" MOSAIC_PENDULUM_BIN="$<TARGET_FILE:mosaic_pendulum>"
    MOSAIC_WALKER_BIN="$<TARGET_FILE:mosaic_walker>"
    MOSAIC_CONTAINER_BIN="$<TARGET_FILE:mosaic_container>" MOSAIC_BUILD_DIR="${CMAKE_BINARY_DIR}"
    MOSAIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  get_property(MOSAIC_COMPONENT_TARGETS GLOBAL PROPERTY MOSAIC_COMPONENT_TARGETS)
  set(MOSAIC_BACKENDS)
  if(MOSAIC_WITH_CYCLONEDDS)
    list(APPEND MOSAIC_BACKENDS mosaic_bridge_cyclonedds)
  endif()
  if(MOSAIC_WITH_FASTDDS)
    list(APPEND MOSAIC_BACKENDS mosaic_bridge_fastdds)
  endif()
  add_dependencies(mosaic_integration_tests mosaic_dds_probe mosaic_launch mosaic_container mosaic_pendulum ${MOSAIC_BACKENDS}
    mosaic_walker ${MOSAIC_COMPONENT_TARGETS})
  if(MOSAIC_WITH_CYCLONEDDS AND MOSAIC_WITH_FASTDDS)
    # One DDS run at a time, so their timing does not depend on each other.
    gtest_discover_tests(mosaic_integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS dds RESOURCE_LOCK dds_runs)
  endif()

  # Three hosts as network namespaces (root only; skipped with a message otherwise).
  add_executable(mosaic_netns_tests integration/netns/hosts_test.cpp)
  target_link_libraries(mosaic_netns_tests PRIVATE GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(mosaic_netns_tests PRIVATE MOSAIC_PENDULUM_BIN="$<TARGET_FILE:mosaic_pendulum>"
    MOSAIC_CONTAINER_BIN="$<TARGET_FILE:mosaic_container>" MOSAIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(mosaic_netns_tests mosaic_container mosaic_pendulum ${MOSAIC_BACKENDS} ${MOSAIC_COMPONENT_TARGETS})
  if(MOSAIC_WITH_CYCLONEDDS AND MOSAIC_WITH_FASTDDS)
    gtest_discover_tests(mosaic_netns_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS netns RESOURCE_LOCK dds_runs)
  endif()

  # ROS 2 wire compatibility: our samples decoded by rosidl introspection.
  if(MOSAIC_ROSIDL_ENABLED AND MOSAIC_WITH_CYCLONEDDS AND MOSAIC_WITH_FASTDDS)
    add_executable(mosaic_interop_tests interop/wire_compat_test.cpp interop/introspection_cdr.cpp)
    target_link_libraries(mosaic_interop_tests PRIVATE mosaic_bridge mosaic_msgs_introspection_cpp GTest::gtest Threads::Threads)
    add_dependencies(mosaic_interop_tests ${MOSAIC_BACKENDS})
    gtest_discover_tests(mosaic_interop_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS dds RESOURCE_LOCK dds_runs)  # one label: a list here splits into words (and so lost RESOURCE_LOCK)
  endif()

  # The Python packages, mosaic_analysis (components/analysis) and mosaic_dds
  # (bridge/python), with pytest in the analysis virtualenv that
  # launch_scripts/mosaic makes (-DMOSAIC_VENV=build/venv). Each test's
  # tmp_path folders go under build/pytest-<test> (pytest clears the folder
  # at its start), not pytest's default /tmp/pytest-of-<user>.
  set(MOSAIC_VENV "" CACHE PATH "The analysis virtualenv (made by launch_scripts/mosaic venv); empty: no Python tests")
  if(MOSAIC_VENV)
    set(PY_ENV "MOSAIC_BIN_DIR=${CMAKE_BINARY_DIR}/bin;MOSAIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/components/analysis:${PROJECT_SOURCE_DIR}/bridge/python;PYTHONDONTWRITEBYTECODE=1")
    set(ANALYSIS_TESTS ${PROJECT_SOURCE_DIR}/components/analysis/tests)
    foreach(t plot install)
      add_test(NAME python.${t} COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_BINARY_DIR}/pytest-${t} ${ANALYSIS_TESTS}/test_${t}.py)
      set_tests_properties(python.${t} PROPERTIES ENVIRONMENT "${PY_ENV}" TIMEOUT 300 LABELS python)
    endforeach()
    set(PY_TESTS ${PROJECT_SOURCE_DIR}/bridge/python/tests)
    add_test(NAME python.topics COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_BINARY_DIR}/pytest-topics ${PY_TESTS}/test_topics.py)
    set_tests_properties(python.topics PROPERTIES ENVIRONMENT "${PY_ENV}" TIMEOUT 300 LABELS python)
    foreach(t live cyclonedds_tool)
      add_test(NAME python.${t} COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_BINARY_DIR}/pytest-${t} ${PY_TESTS}/test_${t}.py)
      set_tests_properties(python.${t} PROPERTIES ENVIRONMENT "${PY_ENV}" TIMEOUT 300 LABELS "python;dds" RESOURCE_LOCK dds_runs)
    endforeach()
  endif()

  # A third task in one folder, through the generic components (README "Adding your own plant").
  add_subdirectory(tasks/point_mass)

  # The libFuzzer targets, built by clang in build/fuzz (label fuzz).
  include(fuzz/ctest.cmake)
endif()
if(MOSAIC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(mosaic_benchmarks bench/step_benchmarks.cpp)
  target_link_libraries(mosaic_benchmarks PRIVATE mosaic_task_pendulum mosaic_task_walker benchmark::benchmark)
endif()

# The layers are a build fact (README "Layout"): with a layer's own include
# roots, a source includes what sits below it and nothing above. Each probe
# compiles one include with exactly the roots the layer's targets get; the
# positive probes show the roots are complete, the WILL_FAIL ones that an
# upward include does not compile. (System headers such as yaml-cpp/yaml.h
# are visible to every layer; that core does not use yaml-cpp is its link line.)
if(MOSAIC_BUILD_TESTS)
  set(MOSAIC_EIGEN_ROOTS $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>)
  set(MOSAIC_LAYER_core ${PROJECT_SOURCE_DIR}/components/core/include ${MOSAIC_EIGEN_ROOTS})
  set(MOSAIC_LAYER_task ${MOSAIC_LAYER_core} ${PROJECT_SOURCE_DIR}/components/task/include)
  set(MOSAIC_LAYER_generic ${MOSAIC_LAYER_task} ${PROJECT_SOURCE_DIR}/components
      $<TARGET_PROPERTY:mosaic_bridge,INTERFACE_INCLUDE_DIRECTORIES>)
  function(mosaic_layer_probe layer header expect)
    string(MAKE_C_IDENTIFIER "${layer}_${header}" id)
    set(src ${CMAKE_CURRENT_BINARY_DIR}/layer_probes/${id}.cpp)
    file(WRITE ${src} "#include \"${header}\"\n")
    add_test(NAME layers.${layer}.${expect}.${header}
             COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only "-I$<JOIN:${MOSAIC_LAYER_${layer}},;-I>" ${src}
             COMMAND_EXPAND_LISTS)
    if(expect STREQUAL "cannot_include")
      set_tests_properties(layers.${layer}.${expect}.${header} PROPERTIES WILL_FAIL TRUE LABELS layers)
    else()
      set_tests_properties(layers.${layer}.${expect}.${header} PROPERTIES LABELS layers)
    endif()
  endfunction()
  mosaic_layer_probe(core mosaic/core/control_step.hpp includes)
  foreach(h mosaic/task/yaml_reader.hpp mosaic/bridge/node.hpp framework/component.hpp pendulum.hpp walker.hpp)
    mosaic_layer_probe(core ${h} cannot_include)
  endforeach()
  mosaic_layer_probe(task mosaic/task/experiment_io.hpp includes)
  foreach(h framework/component.hpp mosaic/bridge/node.hpp pendulum_config.hpp walker_experiment.hpp)
    mosaic_layer_probe(task ${h} cannot_include)
  endforeach()
  mosaic_layer_probe(generic framework/learner_task.hpp includes)
  foreach(h pendulum.hpp pendulum_run.hpp walker_experiment.hpp walker_run.hpp)
    mosaic_layer_probe(generic ${h} cannot_include)
  endforeach()
endif()
