radarplace_test(train_test
  SOURCES instance_loss_test.cc family_loss_test.cc batch_sampler_test.cc batch_loader_test.cc trainer_test.cc
          validation_test.cc condition_augment_test.cc cross_drive_roll_test.cc look_alikes_test.cc
          weight_average_test.cc held_out_validation_test.cc training_log_test.cc tiny_foray.cc
  DEPS radarplace_train radarplace_model radarplace_radar radarplace_sim LABELS unit)
# The recipes, and the command-line options of `radarplace train` / `ablation` that read them.
radarplace_test(training_recipe_test
  SOURCES training_recipe_test.cc ${PROJECT_SOURCE_DIR}/cli/recipe_options.cc
  DEPS radarplace_train radarplace_common nlohmann_json::nlohmann_json LABELS unit)
target_include_directories(training_recipe_test PRIVATE ${PROJECT_SOURCE_DIR})
# `radarplace train` end to end: the recipe it defaults to, and forays without poses.
add_test(NAME train_defaults_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train_defaults_test.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/train_defaults)
set_tests_properties(train_defaults_test PROPERTIES LABELS integration TIMEOUT 300)
# scripts/train-composite: a user's own forays into a two-scale composite.
add_test(NAME train_composite_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train_composite_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/train_composite)
set_tests_properties(train_composite_test PROPERTIES LABELS integration TIMEOUT 300)
# `radarplace ablation --resolutions`: strategies compared as composites, as the shipped model.
add_test(NAME ablation_composite_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ablation_composite_test.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/ablation_composite)
set_tests_properties(ablation_composite_test PROPERTIES LABELS integration TIMEOUT 300)
