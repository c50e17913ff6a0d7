# Simulator throughput: scans/s rendering and rendering + PNG, 1 vs N threads.
add_executable(sim_bench sim_bench.cc)
target_compile_options(sim_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(sim_bench PRIVATE radarplace_sim radarplace_radar opencv_core opencv_imgcodecs)
