# The pendulum of Section 3: plant (Eq 32), rewards (Eqs 30-31), schedule,
# pretraining (Section 3.1), learners (MOSAIC-MR and the baselines of
# Section 3.3), results; no DDS.
add_library(mosaic_task_pendulum STATIC
  pendulum.cpp
  pendulum_config.cpp
  pendulum_experiment.cpp
  pendulum_results.cpp
  pendulum_agents.cpp
  pendulum_checkpoint.cpp)
target_include_directories(mosaic_task_pendulum PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mosaic_task_pendulum PUBLIC mosaic_task_support)

# The library runner.
add_executable(mosaic_pendulum mosaic_pendulum_main.cpp)
target_link_libraries(mosaic_pendulum PRIVATE mosaic_task_pendulum Threads::Threads)

# The task's plug-ins: plant, agent (whole learners, for the baselines),
# recorder, and the pendulum LearnerTask the generic components run on.
mosaic_component(pendulum
  components/pendulum_run.cpp
  components/pendulum_learner_task.cpp
  components/pendulum_plant_node.cpp
  components/agent_node.cpp
  components/recorder_node.cpp
  COMPONENTS mosaic::PendulumPlant mosaic::PendulumAgent mosaic::Recorder
  TASKS pendulum
  LINK mosaic_task_pendulum)

# The optimal reference (issue 13, item 4): the dynamic programme over the
# plant's own step (no I/O) and its command line, which reads the experiment YAML.
add_library(mosaic_pendulum_reference STATIC reference.cpp)
target_link_libraries(mosaic_pendulum_reference PUBLIC mosaic_task_pendulum Threads::Threads)
add_executable(mosaic_reference reference_main.cpp)
target_link_libraries(mosaic_reference PRIVATE mosaic_pendulum_reference)

# The paper's numbers (launch_scripts/paper_numbers.yaml, which the Python
# report reads too) as mosaic/paper_numbers.hpp, for the results tables.
set(MOSAIC_PAPER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/mosaic/paper_numbers.hpp)
add_custom_command(OUTPUT ${MOSAIC_PAPER_HEADER}
  COMMAND ${MOSAIC_PYTHON} ${PROJECT_SOURCE_DIR}/bridge/codegen/mosaic_tables.py paper
          ${PROJECT_SOURCE_DIR}/launch_scripts/paper_numbers.yaml --source launch_scripts/paper_numbers.yaml
          --out ${CMAKE_CURRENT_BINARY_DIR}/generated
  DEPENDS ${PROJECT_SOURCE_DIR}/launch_scripts/paper_numbers.yaml ${PROJECT_SOURCE_DIR}/bridge/codegen/mosaic_tables.py
  COMMENT "Generating mosaic/paper_numbers.hpp from launch_scripts/paper_numbers.yaml")
target_sources(mosaic_task_pendulum PRIVATE ${MOSAIC_PAPER_HEADER})
target_include_directories(mosaic_task_pendulum PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
