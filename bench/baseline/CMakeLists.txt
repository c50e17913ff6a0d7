# Scan Context re-ranking's costs beside the work each service already does per scan.
add_executable(scan_context_bench scan_context_bench.cc)
target_compile_options(scan_context_bench PRIVATE ${RADARPLACE_WARNINGS})
target_include_directories(scan_context_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(scan_context_bench PRIVATE radarplace_baseline radarplace_radar radarplace_place)
