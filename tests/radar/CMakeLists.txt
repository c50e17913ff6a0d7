radarplace_test(radar_test
  SOURCES oxford_png_test.cc mulran_png_test.cc ground_truth_test.cc foray_test.cc
          cartesian_test.cc azimuth_roll_test.cc scan_cache_test.cc preview_test.cc
          png_file_test.cc quarter_turn_test.cc image_shift_test.cc query_views_test.cc
          scan_odometry_test.cc
  DEPS radarplace_radar Threads::Threads opencv_core opencv_imgcodecs opencv_imgproc
  LABELS unit)
