# The generic layers. Each is its own target whose include root holds only
# that layer, so an include from a lower layer to a higher one does not
# compile (README "Layout"):
#   mosaic_core          components/core     MOSAIC-MR itself; Eigen only (no task, no DDS, no YAML)
#   mosaic_task_support  components/task     what every task's experiment shares (YAML reading, result
#                                            files, pretraining data, seed streams); no task, no DDS
#   mosaic_framework     components/framework  the component API, lock-step helpers, the task contract
#                                            (LearnerTask), launch-file and QoS readers; over the bridge
#   generic plug-ins     components/<part>   reward, forward, rl, arbiter: thin nodes over core; the task
#                                            is a parameter
# Tasks (sim/<task>/) sit above core and task support and provide their own
# plug-ins (plant, agent, recorder) and their LearnerTask.

# Core and task support are compiled once (OBJECT libraries) and used two ways:
# as static archives by the library runners and tests, and folded whole into
# libmosaic_framework.so for the component system, so that every plug-in of a
# process runs the one copy of the code there. (Linked statically into each
# plug-in, the reward and forward plug-ins each carried a copy of
# LocalModelBank and the responsibility code: twice the instructions a
# container step runs through, and twice the instruction-cache misses.)
add_library(mosaic_core_objects OBJECT
  core/src/responsibility.cpp
  core/src/spatial_prior.cpp
  core/src/local_model_bank.cpp
  core/src/local_model_state.cpp
  core/src/learned_state.cpp
  core/src/reward_module_bank.cpp
  core/src/forward_module_bank.cpp
  core/src/ngnet.cpp
  core/src/rl_module_bank.cpp
  core/src/lqr.cpp
  core/src/arbiter.cpp
  core/src/value_modules.cpp
  core/src/control_step.cpp)
target_include_directories(mosaic_core_objects PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(mosaic_core_objects PUBLIC Eigen3::Eigen)
add_library(mosaic_core STATIC)  # the objects come with the link below
target_link_libraries(mosaic_core PUBLIC mosaic_core_objects)

add_library(mosaic_task_support_objects OBJECT
  task/src/yaml_reader.cpp
  task/src/experiment_io.cpp
  task/src/pretraining_data.cpp
  task/src/modules_file.cpp
  task/src/checkpoint.cpp
  task/src/durable_file.cpp)
target_include_directories(mosaic_task_support_objects PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/task/include)
target_link_libraries(mosaic_task_support_objects PUBLIC mosaic_core_objects yaml-cpp)
add_library(mosaic_task_support STATIC)
target_link_libraries(mosaic_task_support PUBLIC mosaic_task_support_objects mosaic_core)

# The component system: a shared framework library (the component and task
# registries must be one instance per process), one plug-in library per
# generic component, the container and the launcher. Its include root is
# components/ (framework/..., and the generic parts): never sim/.
add_library(mosaic_framework SHARED
  framework/component_registry.cpp
  framework/lockstep.cpp
  framework/module_bank_node.cpp
  framework/fused_step.cpp
  framework/learner_task.cpp
  framework/plugin_manifest.cpp
  framework/parameters.cpp
  framework/run_options.cpp
  framework/launch_file.cpp
  framework/qos_config.cpp
  framework/start_barrier.cpp
  framework/checkpoints.cpp
  framework/journal.cpp
  $<TARGET_OBJECTS:mosaic_core_objects>
  $<TARGET_OBJECTS:mosaic_task_support_objects>)
target_include_directories(mosaic_framework PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mosaic_framework PUBLIC mosaic_bridge mosaic_task_support PRIVATE ${CMAKE_DL_LIBS})

# mosaic_component(NAME sources... COMPONENTS plugin... [TASKS task...] [LINK lib...]):
# a plug-in library libmosaic_component_NAME.so and its lines in
# build/lib/mosaic_components.manifest (framework/plugin_manifest.hpp), through
# which mosaic_container finds a plug-in by name. COMPONENTS and TASKS must list
# exactly what the library registers (MOSAIC_REGISTER_COMPONENT,
# MOSAIC_REGISTER_LEARNER_TASK): the container checks it after loading.
function(mosaic_component name)
  cmake_parse_arguments(C "" "" "COMPONENTS;TASKS;LINK" ${ARGN})
  if(NOT C_COMPONENTS AND NOT C_TASKS)
    message(FATAL_ERROR "mosaic_component(${name}): list the plug-ins it registers after COMPONENTS (and TASKS)")
  endif()
  add_library(mosaic_component_${name} MODULE ${C_UNPARSED_ARGUMENTS})
  target_link_libraries(mosaic_component_${name} PRIVATE mosaic_framework ${C_LINK})
  set_property(GLOBAL APPEND PROPERTY MOSAIC_COMPONENT_TARGETS mosaic_component_${name})
  foreach(p ${C_COMPONENTS})
    set_property(GLOBAL APPEND PROPERTY MOSAIC_MANIFEST_LINES "component ${p} $<TARGET_FILE_NAME:mosaic_component_${name}>")
  endforeach()
  foreach(t ${C_TASKS})
    set_property(GLOBAL APPEND PROPERTY MOSAIC_MANIFEST_LINES "task ${t} $<TARGET_FILE_NAME:mosaic_component_${name}>")
  endforeach()
endfunction()
mosaic_component(reward reward/reward_node.cpp COMPONENTS mosaic::RewardModules)
mosaic_component(forward forward/forward_node.cpp COMPONENTS mosaic::ForwardModules)
mosaic_component(rl rl/rl_node.cpp COMPONENTS mosaic::RlModules)
mosaic_component(arbiter arbiter/arbiter_node.cpp COMPONENTS mosaic::Arbiter)

add_executable(mosaic_container framework/container_main.cpp)
target_link_libraries(mosaic_container PRIVATE mosaic_framework ${CMAKE_DL_LIBS})

add_executable(mosaic_launch framework/launch_main.cpp)
target_link_libraries(mosaic_launch PRIVATE mosaic_framework)
add_dependencies(mosaic_launch mosaic_container)
