// Synthetic MC-dropout families for lib/place tests: unit-length random means and
// small positive variances, as families look after L2 normalisation.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "lib/place/byte_image.h"
#include "lib/place/route_index.h"

namespace radarplace::place {

inline Place MakePlace(int d, std::mt19937* rng, int64_t ts, float var_scale = 1e-3f) {
  std::normal_distribution<float> g(0, 1);
  std::uniform_real_distribution<float> u(0.5f, 1.5f);
  Place p;
  p.mean.resize(d);
  p.variance.resize(d);
  double nn = 0;
  for (float& v : p.mean) nn += std::pow(v = g(*rng), 2);
  for (float& v : p.mean) v /= std::sqrt(nn);
  for (float& v : p.variance) v = u(*rng) * var_scale;
  p.timestamp_us = ts;
  p.pose = {double(ts), -double(ts), 0.25};
  p.run = "teach-" + std::to_string(ts % 3);
  return p;
}

// `p` revisited: its mean perturbed by `noise` per dimension, renormalised.
inline Place Revisit(const Place& p, float noise, std::mt19937* rng) {
  std::normal_distribution<float> g(0, noise);
  Place q = p;
  double nn = 0;
  for (float& v : q.mean) nn += std::pow(v += g(*rng), 2);
  for (float& v : q.mean) v /= std::sqrt(nn);
  return q;
}

// Hand-written images of earlier route-index versions, for tests that they still load:
// magic, version, dim and count, as every version starts ...
inline void PutOldImageStart(ByteWriter* w, uint32_t version, uint32_t dim, uint64_t count) {
  const char magic[8] = {'R', 'P', 'R', 'O', 'U', 'T', 'E', '1'};
  w->Bytes(magic, sizeof(magic));
  w->Put(version);
  w->Put(dim);
  w->Put(count);
}
// ... and a place's timestamp, pose and run, as every version writes them first.
inline void PutOldPlaceInfo(ByteWriter* w, const Place& p) {
  w->Put(p.timestamp_us);
  w->Put(p.pose.x);
  w->Put(p.pose.y);
  w->Put(p.pose.yaw);
  w->String(p.run);
}

}  // namespace radarplace::place
