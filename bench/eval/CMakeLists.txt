# Route-index recall on real (simulated) families: exact vs approximate vs compact,
# optionally inside a fleet-sized route of other cities' places.
add_executable(route_recall_bench route_recall_bench.cc distractor_families.cc)
target_compile_options(route_recall_bench PRIVATE ${RADARPLACE_WARNINGS})
target_include_directories(route_recall_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(route_recall_bench PRIVATE radarplace_eval radarplace_model radarplace_place
                                                 radarplace_sim radarplace_radar radarplace_common)

# The evaluation's own cost (metrics, miss breakdown) next to its distance matrix.
add_executable(evaluation_cost_bench evaluation_cost_bench.cc)
target_compile_options(evaluation_cost_bench PRIVATE ${RADARPLACE_WARNINGS})
target_include_directories(evaluation_cost_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(evaluation_cost_bench PRIVATE radarplace_eval radarplace_place)
