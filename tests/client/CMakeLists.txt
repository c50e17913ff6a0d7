# The client library: unit pieces, a scripted fake server, the real in-process
# server (when server/ provides it), the CLI and the demo script at tiny scale.
radarplace_test(client_test
  SOURCES shard_map_test.cc summaries_test.cc client_fake_server_test.cc fake_map_service.cc
  DEPS radarplace_client
  LABELS unit)
