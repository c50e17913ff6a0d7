# The gRPC services over lib/: radarplace_server_lib (StartServer, the services, the
# route store) and the radarplace-server binary. No torch headers here: the model is
# reached through lib/model/embedder.h and linked from radarplace_model.
radarplace_library(radarplace_server_lib
  SOURCES grpc_status.cc user_string.cc route_files.cc auth.cc route_index_policy.cc metrics.cc metrics_http.cc embed_batcher.cc scan_decoder.cc
          embedding_core.cc embedding_source.cc embedding_service.cc
          calibration.cc route_store.cc route_store_load.cc localizer.cc route_sequence.cc stream_odometry.cc stream_tracker.cc
          scan_context_descriptor.cc map_service.cc server.cc
  DEPS PUBLIC radarplace_proto radarplace_common radarplace_place radarplace_radar radarplace_model
              radarplace_sequence radarplace_baseline
              gRPC::grpc++ absl::status absl::statusor absl::time absl::synchronization
              spdlog::spdlog
       PRIVATE gRPC::grpc++_reflection prometheus-cpp::core
               absl::strings absl::str_format)

# A deterministic, model-free Embedder for tests, examples and load tests.
radarplace_library(radarplace_server_testing
  SOURCES testing/fake_embedder.cc
  DEPS PUBLIC radarplace_model absl::status absl::statusor)

add_executable(radarplace-server main.cc)
target_compile_options(radarplace-server PRIVATE ${RADARPLACE_WARNINGS})
target_link_libraries(radarplace-server PRIVATE radarplace_server_lib radarplace_common)
install(TARGETS radarplace-server RUNTIME DESTINATION bin COMPONENT server)
