// Synthetic MC-dropout families for lib/place tests: unit-length random means and
// small positive variances, as families look after L2 normalisation.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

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

}  // namespace radarplace::place
