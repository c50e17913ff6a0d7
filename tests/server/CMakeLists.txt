radarplace_test(server_test
  SOURCES auth_test.cc embed_batcher_test.cc scan_decoder_test.cc route_store_test.cc
          server_flow_test.cc bad_input_test.cc auth_roles_test.cc health_metrics_test.cc
          test_support.cc
  DEPS radarplace_server_lib radarplace_server_testing
  LABELS integration)
