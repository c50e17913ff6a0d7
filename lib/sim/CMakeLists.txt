radarplace_library(radarplace_sim
  SOURCES
    city.cc
    drive.cc
    foray_writer.cc
    geometry.cc
    material.cc
    material_grid.cc
    radar_artefacts.cc
    radar_model.cc
    radar_settings.cc
    city_settings.cc
    road_network.cc
    scenario.cc
    scene.cc
    world_image.cc
  DEPS PUBLIC radarplace_radar radarplace_common absl::status absl::statusor absl::strings
       absl::str_format Threads::Threads
       PRIVATE opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
