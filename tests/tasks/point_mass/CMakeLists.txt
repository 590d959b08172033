# The point mass (README "Adding your own plant"): a task in one folder.
#   mosaic_task_point_mass   the task: plant, rewards, schedule, pretraining, files; no DDS
#   mosaic_point_mass        the library runner (core::MosaicMrLearner), the reference
#   mosaic_component(point_mass ...)  its plug-ins: the plant component and the LearnerTask
# It sees only the public layers (core, task support, framework), as a task
# outside this repository would.
add_library(mosaic_task_point_mass STATIC point_mass.cpp)
target_include_directories(mosaic_task_point_mass PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mosaic_task_point_mass PUBLIC mosaic_task_support)
# The plant's arithmetic must be the one written (no fused multiply-add), so
# that a plant in another language computes the same doubles.
target_compile_options(mosaic_task_point_mass PRIVATE -ffp-contract=off)

add_executable(mosaic_point_mass point_mass_main.cpp)
target_link_libraries(mosaic_point_mass PRIVATE mosaic_task_point_mass)

mosaic_component(point_mass
  components/point_mass_learner_task.cpp
  components/point_mass_plant_node.cpp
  COMPONENTS mosaic::PointMassPlant
  TASKS point_mass
  LINK mosaic_task_point_mass)
target_compile_options(mosaic_component_point_mass PRIVATE -ffp-contract=off)

# The tests: library improvement and component runs equal the library
# (one process; four processes on Cyclone DDS and on Fast DDS), and the
# Python plant over DDS equal to the C++ plant.
add_executable(mosaic_point_mass_tests point_mass_test.cpp)
target_link_libraries(mosaic_point_mass_tests PRIVATE mosaic_task_point_mass GTest::gtest GTest::gtest_main)
target_compile_definitions(mosaic_point_mass_tests PRIVATE
  POINT_MASS_DIR="${CMAKE_CURRENT_SOURCE_DIR}" POINT_MASS_BIN="$<TARGET_FILE:mosaic_point_mass>"
  MOSAIC_LAUNCH_BIN="$<TARGET_FILE:mosaic_launch>")
add_dependencies(mosaic_point_mass_tests mosaic_point_mass mosaic_launch mosaic_container mosaic_component_point_mass
  mosaic_component_reward mosaic_component_forward mosaic_component_rl mosaic_component_arbiter ${MOSAIC_BACKENDS})
gtest_discover_tests(mosaic_point_mass_tests TEST_PREFIX point_mass. DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 LABELS dds RESOURCE_LOCK dds_runs)

if(MOSAIC_VENV)
  add_test(NAME point_mass.python_plant
           COMMAND ${MOSAIC_VENV}/bin/python -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_BINARY_DIR}/pytest-point_mass_python_plant
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_python_plant.py)  # tmp_path under the build, not /tmp
  set_tests_properties(point_mass.python_plant PROPERTIES
    ENVIRONMENT "${PY_ENV};POINT_MASS_BIN=$<TARGET_FILE:mosaic_point_mass>"
    TIMEOUT 300 LABELS "python;dds;point_mass" RESOURCE_LOCK dds_runs)
endif()
