radarplace_test(model_test SOURCES model_test.cc DEPS radarplace_model LABELS unit)
