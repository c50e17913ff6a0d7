radarplace_test(sim_test
  SOURCES sensor_model_test.cc forays_test.cc world_test.cc radar_settings_test.cc city_settings_test.cc
  DEPS radarplace_sim radarplace_radar
  LABELS unit)
