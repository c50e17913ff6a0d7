# Polar->Cartesian throughput: our SDK-exact table walk vs OpenCV's cv::warpPolar.
add_executable(radar_p2c_bench polar_to_cartesian_bench.cc)
target_compile_options(radar_p2c_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radar_p2c_bench PRIVATE radarplace_radar opencv_core opencv_imgproc)
# Oxford PNG write/read rates and the scan cache's hit path.
add_executable(radar_io_bench oxford_io_bench.cc)
target_compile_options(radar_io_bench PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radar_io_bench PRIVATE radarplace_radar opencv_core opencv_imgcodecs)
# Radar odometry per scan pair against one phase correlation and one scan decode.
add_executable(radar_odometry_bench scan_odometry_bench.cc)
target_compile_options(radar_odometry_bench PRIVATE ${RADARPLACE_WARNINGS})
target_include_directories(radar_odometry_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(radar_odometry_bench PRIVATE radarplace_radar opencv_core opencv_imgproc)
