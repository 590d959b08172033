# The two-link walker of Section 4: plant, rewards (Eqs 35-36), pretraining,
# LQR-derived value modules, results; no DDS.
add_library(mosaic_task_walker STATIC
  walker.cpp
  walker_experiment.cpp
  walker_starts.cpp
  walker_agent.cpp
  walker_checkpoint.cpp)
target_include_directories(mosaic_task_walker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mosaic_task_walker PUBLIC mosaic_task_support)

add_executable(mosaic_walker mosaic_walker_main.cpp)
target_link_libraries(mosaic_walker PRIVATE mosaic_task_walker Threads::Threads)

mosaic_component(walker
  components/walker_run.cpp
  components/walker_learner_task.cpp
  components/walker_plant_node.cpp
  components/walker_agent_node.cpp
  components/walker_recorder_node.cpp
  COMPONENTS mosaic::WalkerPlant mosaic::WalkerAgent mosaic::WalkerRecorder
  TASKS walker
  LINK mosaic_task_walker)
