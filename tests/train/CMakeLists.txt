radarplace_test(train_test
  SOURCES instance_loss_test.cc batch_sampler_test.cc batch_loader_test.cc trainer_test.cc
          validation_test.cc condition_augment_test.cc cross_drive_roll_test.cc tiny_foray.cc
  DEPS radarplace_train radarplace_model radarplace_radar radarplace_sim LABELS unit)
