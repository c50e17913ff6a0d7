radarplace_test(model_test SOURCES model_test.cc ring_and_head_test.cc DEPS radarplace_model LABELS unit)
radarplace_test(tensor_memory_pool_test SOURCES tensor_memory_pool_test.cc DEPS radarplace_model
  LABELS unit)
