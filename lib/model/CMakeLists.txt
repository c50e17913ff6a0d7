# The embedding network. Only this module and lib/train include libtorch; the public
# interface (embedder.h, model_manifest.h, network_config.h, default_model.h,
# composite_embedder.h) is torch-free.
radarplace_library(radarplace_model
  SOURCES network_config.cc model_manifest.cc networks.cc model_folder.cc embedder.cc
          tensor_memory_pool.cc default_model.cc composite_embedder.cc
  DEPS PUBLIC radarplace_common absl::status absl::statusor absl::strings absl::str_format ${TORCH_LIBRARIES}
       PRIVATE nlohmann_json::nlohmann_json)
# The shipped model (models/default), found from the source tree unless
# RADARPLACE_MODEL_DIR names another copy.
set_source_files_properties(default_model.cc PROPERTIES COMPILE_DEFINITIONS
  RADARPLACE_DEFAULT_MODEL_DIR="${PROJECT_SOURCE_DIR}/models/default")
