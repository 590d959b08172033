# The learning architecture (no middleware types anywhere in it).
add_library(mosaic_common
  common/src/responsibility.cpp
  common/src/spatial_prior.cpp
  common/src/local_model_bank.cpp
  common/src/yaml_reader.cpp)
target_include_directories(mosaic_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common/include ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mosaic_common PUBLIC Eigen3::Eigen yaml-cpp)

add_library(mosaic_reward reward/reward_module_bank.cpp)
target_link_libraries(mosaic_reward PUBLIC mosaic_common)
add_library(mosaic_forward forward/forward_module_bank.cpp)
target_link_libraries(mosaic_forward PUBLIC mosaic_common)
add_library(mosaic_rl rl/ngnet.cpp rl/rl_module_bank.cpp rl/lqr.cpp)
target_link_libraries(mosaic_rl PUBLIC mosaic_common)
add_library(mosaic_arbiter arbiter/arbiter.cpp)
target_link_libraries(mosaic_arbiter PUBLIC mosaic_common)
add_library(mosaic_agent agent/pendulum_agents.cpp agent/walker_agent.cpp)
target_link_libraries(mosaic_agent PUBLIC mosaic_reward mosaic_forward mosaic_rl mosaic_arbiter)

add_library(mosaic_experiment
  experiment/pendulum_config.cpp
  experiment/pendulum_experiment.cpp
  experiment/pendulum_results.cpp
  experiment/experiment_io.cpp
  experiment/pretraining_data.cpp
  experiment/walker_experiment.cpp)
target_link_libraries(mosaic_experiment PUBLIC mosaic_agent mosaic_sim)

add_executable(mosaic_pendulum experiment/mosaic_pendulum_main.cpp)
target_link_libraries(mosaic_pendulum PRIVATE mosaic_experiment Threads::Threads)

add_executable(mosaic_walker experiment/mosaic_walker_main.cpp)
target_link_libraries(mosaic_walker PRIVATE mosaic_experiment Threads::Threads)

# The component system: a shared framework library (the registry must be one
# instance per process), one plug-in library per component, the container.
add_library(mosaic_framework SHARED
  framework/component_registry.cpp
  framework/pendulum_run.cpp
  framework/launch_file.cpp
  framework/qos_config.cpp
  framework/start_barrier.cpp
  framework/walker_run.cpp)
target_include_directories(mosaic_framework PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(mosaic_framework PUBLIC mosaic_bridge mosaic_experiment yaml-cpp)

function(mosaic_component target)
  add_library(mosaic_component_${target} MODULE ${ARGN})
  target_link_libraries(mosaic_component_${target} PRIVATE mosaic_framework)
endfunction()
mosaic_component(pendulum_plant plant/pendulum_plant_node.cpp)
mosaic_component(reward reward/reward_node.cpp)
mosaic_component(forward forward/forward_node.cpp)
mosaic_component(rl rl/rl_node.cpp)
mosaic_component(arbiter arbiter/arbiter_node.cpp)
mosaic_component(recorder recorder/recorder_node.cpp)
mosaic_component(agent agent/agent_node.cpp)
mosaic_component(walker_plant plant/walker_plant_node.cpp)
mosaic_component(walker_agent agent/walker_agent_node.cpp)

add_executable(mosaic_container framework/container_main.cpp)
target_link_libraries(mosaic_container PRIVATE mosaic_framework ${CMAKE_DL_LIBS})

add_executable(mosaic_launch framework/launch_main.cpp)
target_link_libraries(mosaic_launch PRIVATE mosaic_framework)
add_dependencies(mosaic_launch mosaic_container)
