# The fleet client: a thin library (gRPC + lib/radar; no libtorch, no FAISS) and the
# radarplace-client tool.
radarplace_library(radarplace_client
  SOURCES connection.cc shard_map.cc scan_preparation.cc localize_session.cc
          radarplace_client.cc foray_places.cc latency_recorder.cc recall_summary.cc
          load_test.cc process_usage.cc
  DEPS PUBLIC radarplace_proto radarplace_radar radarplace_baseline absl::status absl::statusor absl::strings
              absl::str_format
       PRIVATE nlohmann_json::nlohmann_json)

add_executable(radarplace-client
  cli/main.cc cli/client_flags.cc cli/teach_command.cc cli/localize_command.cc
  cli/routes_command.cc cli/loadtest_command.cc)
target_compile_options(radarplace-client PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radarplace-client PRIVATE radarplace_client radarplace_common
                      nlohmann_json::nlohmann_json)
install(TARGETS radarplace-client RUNTIME DESTINATION bin COMPONENT client)

# Container health checks: gRPC only, so the runtime image needs no more libraries.
add_executable(radarplace-health-probe health_probe.cc)
target_compile_options(radarplace-health-probe PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radarplace-health-probe PRIVATE gRPC::grpc++)
install(TARGETS radarplace-health-probe RUNTIME DESTINATION bin COMPONENT client)

# The library, headers and packages that `cmake --install` puts under a prefix.
add_subdirectory(install)
