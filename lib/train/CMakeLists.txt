# Unsupervised training: batch strategies, instance loss, batch preparation, trainer.
# trainer.h, batch_sampler.h, batch_loader.h, loss_curve.h, validation.h, held_out_validation.h
# and training_setup.h
# (internal) are torch-free;
# instance_loss.h, family_loss.h, checkpoint.h, weight_average.h and look_alike_mining.h are internal (torch).
# Torch TUs: instance_loss.cc, family_loss.cc, checkpoint.cc, weight_average.cc, trainer.cc, look_alike_mining.cc.
radarplace_library(radarplace_train
  SOURCES batch_sampler.cc batch_loader.cc condition_augment.cc loss_curve.cc instance_loss.cc family_loss.cc validation.cc training_log.cc checkpoint.cc weight_average.cc trainer.cc training_setup.cc training_recipe.cc held_out_validation.cc look_alikes.cc look_alike_mining.cc init_model.cc
  DEPS PUBLIC radarplace_model radarplace_eval radarplace_radar radarplace_common absl::status absl::statusor
       absl::strings absl::str_format
       PRIVATE opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
