# Service overhead (gRPC LocalizeScan vs the same search in-process), route search cost
# and dynamic batching, printed side by side as ratios.
add_executable(server_bench server_bench.cc)
target_compile_options(server_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(server_bench PRIVATE radarplace_server_lib radarplace_server_testing
                      radarplace_common absl::strings absl::str_format)
