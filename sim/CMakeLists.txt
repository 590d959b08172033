# Plant dynamics. Depends on the shared geometry helpers only.
add_library(mosaic_sim pendulum.cpp walker.cpp)
target_include_directories(mosaic_sim PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/components/common/include)
target_link_libraries(mosaic_sim PUBLIC Eigen3::Eigen)

# The optimal reference of the pendulum (issue 13, item 4): the dynamic
# programme (no I/O) and its command line, which reads the experiment YAML.
add_library(mosaic_pendulum_reference pendulum/reference.cpp)
target_link_libraries(mosaic_pendulum_reference PUBLIC mosaic_sim Threads::Threads)
add_executable(mosaic_reference pendulum/reference_main.cpp)
target_link_libraries(mosaic_reference PRIVATE mosaic_pendulum_reference mosaic_experiment)
