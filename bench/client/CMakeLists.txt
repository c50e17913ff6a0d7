# What a fleet costs: bytes per scan by preparation, and the map shard's query cost
# at d=256 and d=4096 (in-process server, model-free embedder).
add_executable(fleet_bench fleet_bench.cc)
target_compile_options(fleet_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(fleet_bench PRIVATE radarplace_client radarplace_server_lib
                      radarplace_server_testing)
