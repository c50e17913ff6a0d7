# Route-index recall on real (simulated) families: exact vs approximate vs compact.
add_executable(route_recall_bench route_recall_bench.cc)
target_compile_options(route_recall_bench PRIVATE ${RADARPLACE_WARNINGS})
target_include_directories(route_recall_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(route_recall_bench PRIVATE radarplace_eval radarplace_model radarplace_place
                                                 radarplace_radar radarplace_common)
