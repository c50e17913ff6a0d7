radarplace_test(server_test
  SOURCES auth_test.cc embed_batcher_test.cc scan_decoder_test.cc route_store_test.cc route_index_policy_test.cc route_store_fault_test.cc localizer_test.cc
          server_flow_test.cc query_search_test.cc hostile_input_test.cc stream_sequence_test.cc bad_input_test.cc auth_roles_test.cc health_metrics_test.cc
          scan_context_rerank_test.cc test_support.cc
  DEPS radarplace_server_lib radarplace_server_testing
  LABELS integration)

# The same server for clients in other languages (tests/python).
add_executable(server_test_host server_test_host.cc)
target_link_libraries(server_test_host PRIVATE radarplace_server_lib radarplace_server_testing
                      radarplace_common)
if(RADARPLACE_BUILD_TESTS)
  add_test(NAME python_client_test
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/python/test_python_client.py
                   --server $<TARGET_FILE:server_test_host>
                   --proto-dir ${PROJECT_SOURCE_DIR}/proto)
  set_tests_properties(python_client_test PROPERTIES LABELS integration TIMEOUT 120)
endif()

# SIGKILL at random points of uploads, inside the commit window too (crash_test.py; the
# 50-kill run docs/services.md reports is the same script with --kills 50).
if(RADARPLACE_BUILD_TESTS)
  add_test(NAME server_crash_test
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/crash_test.py
                   --server $<TARGET_FILE:radarplace-server> --proto-dir ${PROJECT_SOURCE_DIR}/proto
                   --model-dir ${PROJECT_SOURCE_DIR}/models/default --kills 5)
  set_tests_properties(server_crash_test PROPERTIES LABELS integration TIMEOUT 300)
endif()

# The same server with a real model and simulated forays (made on first run, cached).
# Only real_model_test.sh runs it, after making its fixtures.
radarplace_test(server_real_model_test
  SOURCES real_model_test.cc test_support.cc
  DEPS radarplace_server_lib radarplace_server_testing radarplace_client
  LABELS slow NO_DISCOVER)
if(RADARPLACE_BUILD_TESTS)
  add_test(NAME server_real_model_fixture_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/real_model_test.sh ${PROJECT_BINARY_DIR}
                   $<TARGET_FILE:server_real_model_test>)
  set_tests_properties(server_real_model_fixture_test PROPERTIES LABELS slow TIMEOUT 600)
endif()
