// Deterministic random numbers for the simulator.
//
// Every random quantity in a simulated foray derives from a 64-bit seed through
// these functions, never from std:: distributions (whose output differs between
// standard libraries), so a seed reproduces the same bytes on every platform and
// with any number of threads. Rng is a value type; give each thread its own.
#pragma once

#include <cmath>
#include <cstdint>

#include "lib/common/unit_interval.h"

namespace radarplace::sim {

// SplitMix64 finaliser: a strong 64-bit mix, used to derive child seeds.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A child seed for (parent, a, b): independent streams for e.g. (foray, scan).
inline uint64_t DeriveSeed(uint64_t parent, uint64_t a, uint64_t b = 0) {
  return Mix64(Mix64(parent ^ Mix64(a + 0x1234567ull)) ^ Mix64(b + 0x89ABCDEFull));
}

// Hash of an integer grid coordinate to [0, 1): fixed per-cell texture.
inline double CellHash01(uint64_t seed, int64_t x, int64_t y) {
  const uint64_t h = Mix64(seed ^ Mix64(static_cast<uint64_t>(x) * 0x9E3779B1ull +
                                        (static_cast<uint64_t>(y) << 32)));
  return UnitInterval(h);
}

// xoshiro256** generator seeded by SplitMix64.
class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t s = seed;
    for (auto& word : state_) {
      s += 0x9E3779B97F4A7C15ull;
      word = Mix64(s);
    }
  }

  uint64_t Next() {
    const uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }

  // Uniform in [0, 1).
  double Uniform() { return UnitInterval(Next()); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive).
  int UniformInt(int lo, int hi) {
    return lo + static_cast<int>(Uniform() * static_cast<double>(hi - lo + 1));
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal by Box–Muller (one value per call; simple and portable).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Exponential with unit mean: the power of a Rayleigh-amplitude (speckle) return.
  double Exponential() { return -std::log(1.0 - Uniform()); }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t state_[4];
};

}  // namespace radarplace::sim
