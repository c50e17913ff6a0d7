# Training benchmarks: one step in C++ vs PyTorch; placement check of a trained model.
add_executable(train_step_bench train_step_bench.cc)
target_link_libraries(train_step_bench PRIVATE radarplace_train radarplace_model radarplace_common)
target_compile_definitions(train_step_bench PRIVATE RADARPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(place_check place_check.cc)
target_link_libraries(place_check PRIVATE radarplace_train radarplace_model radarplace_radar)
add_executable(look_alikes_bench look_alikes_bench.cc)
target_link_libraries(look_alikes_bench PRIVATE radarplace_train radarplace_common)
