radarplace_test(common_test SOURCES arg_parser_test.cc env_test.cc fnv1a_test.cc openmp_wait_test.cc quantile_test.cc system_memory_test.cc DEPS radarplace_common LABELS unit)
