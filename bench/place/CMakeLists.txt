# Distance matrices (blocked BLAS vs pair-by-pair) and route search (FAISS vs FAISS + KL).
add_executable(place_bench place_bench.cc)
target_compile_options(place_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(place_bench PRIVATE radarplace_place)
