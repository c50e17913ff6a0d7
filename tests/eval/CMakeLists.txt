radarplace_test(eval_test
  SOURCES metrics_test.cc pipeline_test.cc recipe_test.cc figures_test.cc sequence_eval_test.cc
          scan_context_rerank_test.cc miss_breakdown_test.cc metrics_summary_test.cc
          combined_ranking_test.cc miss_detection_test.cc paired_outcomes_test.cc
  DEPS radarplace_eval radarplace_sim radarplace_radar nlohmann_json::nlohmann_json opencv_imgcodecs
  LABELS unit)
# recipe_test runs the `radarplace eval` command line end to end.
if(TARGET radarplace AND TARGET eval_test)
  add_dependencies(eval_test radarplace)
endif()
