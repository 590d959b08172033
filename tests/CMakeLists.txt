if(MOSAIC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB MOSAIC_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
  add_executable(mosaic_unit_tests ${MOSAIC_UNIT_TESTS})
  target_link_libraries(mosaic_unit_tests PRIVATE mosaic_experiment mosaic_bridge mosaic_framework GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(mosaic_unit_tests PRIVATE MOSAIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             MOSAIC_PENDULUM_BIN="$<TARGET_FILE:mosaic_pendulum>"
                             MOSAIC_WALKER_BIN="$<TARGET_FILE:mosaic_walker>")
  add_dependencies(mosaic_unit_tests mosaic_pendulum mosaic_walker)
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
  set(MOSAIC_BACKENDS)
  if(MOSAIC_WITH_CYCLONEDDS)
    list(APPEND MOSAIC_BACKENDS mosaic_bridge_cyclonedds)
  endif()
  if(MOSAIC_WITH_FASTDDS)
    list(APPEND MOSAIC_BACKENDS mosaic_bridge_fastdds)
  endif()
  add_dependencies(mosaic_integration_tests mosaic_dds_probe mosaic_launch mosaic_container mosaic_pendulum ${MOSAIC_BACKENDS}
    mosaic_component_pendulum_plant mosaic_component_reward mosaic_component_forward mosaic_component_rl
    mosaic_component_arbiter mosaic_component_recorder mosaic_component_agent
    mosaic_walker mosaic_component_walker_plant mosaic_component_walker_agent)
  if(MOSAIC_WITH_CYCLONEDDS AND MOSAIC_WITH_FASTDDS)
    # One DDS run at a time, so their timing does not depend on each other.
    gtest_discover_tests(mosaic_integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS dds RESOURCE_LOCK dds_runs)
  endif()

  # ROS 2 wire compatibility: our samples decoded by rosidl introspection.
  if(MOSAIC_ROSIDL_ENABLED AND MOSAIC_WITH_CYCLONEDDS AND MOSAIC_WITH_FASTDDS)
    add_executable(mosaic_interop_tests interop/wire_compat_test.cpp interop/introspection_cdr.cpp)
    target_link_libraries(mosaic_interop_tests PRIVATE mosaic_bridge mosaic_msgs_introspection_cpp GTest::gtest Threads::Threads)
    add_dependencies(mosaic_interop_tests ${MOSAIC_BACKENDS})
    gtest_discover_tests(mosaic_interop_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS "dds;ros2" RESOURCE_LOCK dds_runs)
  endif()

  # The Python packages, mosaic_analysis (components/analysis) and mosaic_dds
  # (bridge/python), with pytest in the analysis virtualenv that
  # launch_scripts/mosaic makes (-DMOSAIC_VENV=build/venv).
  set(MOSAIC_VENV "" CACHE PATH "The analysis virtualenv (made by launch_scripts/mosaic venv); empty: no Python tests")
  if(MOSAIC_VENV)
    set(PY_ENV "MOSAIC_BIN_DIR=${CMAKE_BINARY_DIR}/bin;MOSAIC_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/components/analysis:${PROJECT_SOURCE_DIR}/bridge/python;PYTHONDONTWRITEBYTECODE=1")
    set(ANALYSIS_TESTS ${PROJECT_SOURCE_DIR}/components/analysis/tests)
    foreach(t plot install)
      add_test(NAME python.${t} COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider ${ANALYSIS_TESTS}/test_${t}.py)
      set_tests_properties(python.${t} PROPERTIES ENVIRONMENT "${PY_ENV}" TIMEOUT 300 LABELS python)
    endforeach()
    set(PY_TESTS ${PROJECT_SOURCE_DIR}/bridge/python/tests)
    add_test(NAME python.topics COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider ${PY_TESTS}/test_topics.py)
    set_tests_properties(python.topics PROPERTIES ENVIRONMENT "${PY_ENV}" TIMEOUT 300 LABELS python)
    foreach(t live cyclonedds_tool)
      add_test(NAME python.${t} COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider ${PY_TESTS}/test_${t}.py)
      set_tests_properties(python.${t} PROPERTIES ENVIRONMENT "${PY_ENV}" TIMEOUT 300 LABELS "python;dds" RESOURCE_LOCK dds_runs)
    endforeach()
  endif()
endif()
if(MOSAIC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(mosaic_benchmarks bench/step_benchmarks.cpp)
  target_link_libraries(mosaic_benchmarks PRIVATE mosaic_experiment benchmark::benchmark)
endif()
