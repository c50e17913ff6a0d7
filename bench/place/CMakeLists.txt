# Distance matrices (blocked BLAS vs pair-by-pair) and route search (FAISS vs FAISS + KL).
add_executable(place_bench place_bench.cc)
target_compile_options(place_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(place_bench PRIVATE radarplace_place)
# Flat vs HNSW vs IVF search at 10k–1M places, and exact vs compact family memory.
add_executable(index_scale_bench index_scale_bench.cc)
target_compile_options(index_scale_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(index_scale_bench PRIVATE radarplace_place)
