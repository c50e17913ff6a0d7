# The client library: unit pieces and a scripted fake server (client_test), the
# real in-process server and three-shard sharding (client_server_test).
radarplace_test(client_test
  SOURCES shard_map_test.cc summaries_test.cc client_fake_server_test.cc fake_map_service.cc
  DEPS radarplace_client
  LABELS unit)

radarplace_test(client_server_test
  SOURCES client_server_test.cc sharding_test.cc server_fixture.cc tiny_foray.cc
          fake_map_service.cc
  DEPS radarplace_client radarplace_server_lib radarplace_server_testing
  LABELS integration)

radarplace_test(client_cli_test
  SOURCES cli_test.cc server_fixture.cc tiny_foray.cc fake_map_service.cc
  DEPS radarplace_client radarplace_server_lib radarplace_server_testing
       nlohmann_json::nlohmann_json
  LABELS integration)
if(TARGET client_cli_test)
  add_dependencies(client_cli_test radarplace-client)
endif()
