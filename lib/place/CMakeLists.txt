# Place similarity: distances (BLAS) and the per-route index (FAISS + KL re-ranking).
# Only this module sees FAISS. Pose2D comes from lib/radar's header alone.
radarplace_library(radarplace_place
  SOURCES distances.cc family_bounds.cc family_projection.cc route_index.cc route_index_image.cc search_structure.cc
          variance_codec.cc
  DEPS PUBLIC radarplace_common absl::status absl::statusor absl::strings
       PRIVATE faiss OpenMP::OpenMP_CXX ${BLAS_LIBRARIES})
