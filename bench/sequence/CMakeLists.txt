# Sequence filter per-scan cost with a confident belief vs the global search it replaces.
add_executable(sequence_bench sequence_bench.cc)
target_compile_options(sequence_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(sequence_bench PRIVATE radarplace_sequence radarplace_place)
