# Sequence-aware localization: the route track, the calibrated observation model, the
# per-trajectory filter and the SeqSLAM baseline. No FAISS, libtorch or gRPC: the server
# and the offline tools feed it distances through PlaceScorer.
radarplace_library(radarplace_sequence
  SOURCES route_track.cc observation_model.cc sequence_filter.cc sequence_filter_motion.cc
          sequence_filter_state.cc seqslam.cc
  DEPS PUBLIC absl::status absl::statusor absl::strings Threads::Threads)
