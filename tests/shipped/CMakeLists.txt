radarplace_test(shipped_model_test SOURCES shipped_model_test.cc
  DEPS radarplace_eval radarplace_sim radarplace_model nlohmann_json::nlohmann_json LABELS unit)
