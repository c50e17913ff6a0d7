# Polar->Cartesian throughput: our SDK-exact table walk vs OpenCV's cv::warpPolar.
add_executable(radar_p2c_bench polar_to_cartesian_bench.cc)
target_compile_options(radar_p2c_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radar_p2c_bench PRIVATE radarplace_radar opencv_core opencv_imgproc)
# Oxford PNG write/read rates and the scan cache's hit path.
add_executable(radar_io_bench oxford_io_bench.cc)
target_compile_options(radar_io_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radar_io_bench PRIVATE radarplace_radar opencv_core opencv_imgcodecs)
