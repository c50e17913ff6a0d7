# Evaluation: the paper's metrics, figures, reports, recipes and foray embedding helpers.
# Sees the model only through the torch-free lib/model/embedder.h.
radarplace_library(radarplace_eval
  SOURCES metrics.cc plot.cc figures.cc report.cc embed_foray.cc run_method.cc recipe.cc
          sequence_eval.cc scan_context_rerank.cc miss_breakdown.cc miss_figure.cc metrics_summary.cc
          combined_ranking.cc miss_detection.cc paired_outcomes.cc
  DEPS PUBLIC radarplace_place radarplace_sequence radarplace_baseline radarplace_radar radarplace_common
              absl::status absl::statusor absl::strings Threads::Threads
       PRIVATE opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
