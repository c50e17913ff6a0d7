radarplace_test(model_test SOURCES model_test.cc ring_and_head_test.cc DEPS radarplace_model LABELS unit)
radarplace_test(composite_test SOURCES composite_test.cc composite_layout_test.cc DEPS radarplace_model radarplace_place radarplace_radar
  LABELS unit)
radarplace_test(tensor_memory_pool_test SOURCES tensor_memory_pool_test.cc DEPS radarplace_model
  LABELS unit)
# composite_test runs `radarplace compose` end to end.
if(TARGET radarplace AND TARGET composite_test)
  add_dependencies(composite_test radarplace)
endif()
