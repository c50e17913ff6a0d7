radarplace_test(eval_test
  SOURCES metrics_test.cc pipeline_test.cc
  DEPS radarplace_eval radarplace_radar nlohmann_json::nlohmann_json opencv_imgcodecs
  LABELS unit)
