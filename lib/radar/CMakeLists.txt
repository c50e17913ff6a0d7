# Radar data: PolarScan, Oxford/MulRan PNG I/O, forays with ground truth, the SDK's
# polar->Cartesian conversion, azimuth roll and a bounded scan cache. No gRPC/torch/FAISS.
radarplace_library(radarplace_radar
  SOURCES polar_scan.cc png_file.cc oxford_png.cc mulran_png.cc ground_truth.cc foray.cc
          cartesian.cc cartesian_cache.cc azimuth_roll.cc quarter_turn.cc image_shift.cc query_views.cc
          scan_cache.cc preview.cc
          scan_odometry.cc foray_odometry.cc
  DEPS PUBLIC radarplace_common absl::status absl::statusor absl::strings opencv_core
       PRIVATE opencv_imgcodecs opencv_imgproc)
