# The embedding network. Only this module and lib/train include libtorch; the public
# interface (embedder.h, model_manifest.h, network_config.h) is torch-free.
radarplace_library(radarplace_model
  SOURCES network_config.cc model_manifest.cc networks.cc model_folder.cc embedder.cc
          tensor_memory_pool.cc
  DEPS PUBLIC absl::status absl::statusor absl::strings absl::str_format ${TORCH_LIBRARIES}
       PRIVATE nlohmann_json::nlohmann_json)
