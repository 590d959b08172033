# Plant dynamics. Depends on the shared geometry helpers only.
add_library(mosaic_sim pendulum.cpp walker.cpp)
target_include_directories(mosaic_sim PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/components/common/include)
target_link_libraries(mosaic_sim PUBLIC Eigen3::Eigen)
