// Per-scan cost of the sequence filter, printed side by side in one run:
//   global   RouteIndex::Search (FAISS over all places + KL re-rank of 25), the search
//            a memoryless localization pays every scan;
//   local    one SequenceFilter::Step with a confident belief and no global search:
//            KL to the places under its hypotheses and to the reference places, plus
//            predict/update;
//   stream   the filter's mean per-scan cost over a stream, with its periodic global
//            search (every FilterOptions::global_every scans) included;
// at 1k, 10k and 100k places (d = 256, the lite model). The local step must stay flat
// as the route grows; the ratios say what sequence tracking saves.
//
//   sequence_bench [--quick]   (--quick: 1k and 10k only)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "lib/place/distances.h"
#include "lib/place/route_index.h"
#include "lib/sequence/observation_model.h"
#include "lib/sequence/route_track.h"
#include "lib/sequence/sequence_filter.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace seq = radarplace::sequence;
namespace place = radarplace::place;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Us(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

constexpr int kDim = 256;
constexpr double kSpacing = 2.25;  // metres between places (9 m/s at 4 Hz)

// Families drifting smoothly along the route: neighbouring places look alike, distant
// ones do not, as with a real teach run.
struct Route {
  std::vector<float> mean, variance;
  std::vector<seq::TrackPlace> places;
};

void Normalise(float* v) {
  double n = 0;
  for (int k = 0; k < kDim; ++k) n += double(v[k]) * v[k];
  const float inv = static_cast<float>(1 / std::sqrt(n));
  for (int k = 0; k < kDim; ++k) v[k] *= inv;
}

Route MakeRoute(int64_t n, uint32_t seed) {
  Route r;
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  r.mean.resize(n * kDim);
  r.variance.assign(n * kDim, 0.2f / kDim);
  std::vector<float> walk(kDim);
  for (float& x : walk) x = g(rng);
  for (int64_t i = 0; i < n; ++i) {
    for (int k = 0; k < kDim; ++k) walk[k] = 0.97f * walk[k] + 0.25f * g(rng);
    std::copy(walk.begin(), walk.end(), r.mean.begin() + i * kDim);
    Normalise(r.mean.data() + i * kDim);
    // A road on a grid of 1 km blocks, so positions stay in a city-sized square.
    const double s = i * kSpacing;
    const double lane = std::floor(s / 1000.0), along = std::fmod(s, 1000.0);
    radarplace::radar::Pose2D p{int64_t(lane) % 2 == 0 ? along : 1000 - along, lane * 30.0, 0};
    r.places.push_back({"teach", 1'000'000 + i * 250'000, p});
  }
  return r;
}

// Scores a query family against the index (global) or chosen places (local).
class IndexScorer : public seq::PlaceScorer {
 public:
  IndexScorer(const place::RouteIndex* index, const Route* route, const float* q_mean,
              const float* q_var)
      : index_(index), route_(route), q_mean_(q_mean), q_var_(q_var) {}
  absl::StatusOr<std::vector<seq::ScoredPlace>> Nearest(int k) override {
    place::SearchOptions o;
    o.top_k = k;
    o.num_candidates = k;
    auto found = index_->Search(q_mean_, q_var_, o);
    if (!found.ok()) return found.status();
    std::vector<seq::ScoredPlace> out;
    for (const auto& c : *found) out.push_back({c.place_id, c.kl});
    return out;
  }
  absl::Status Score(const std::vector<int64_t>& ids, std::vector<float>* out) override {
    out->resize(ids.size());
    for (size_t i = 0; i < ids.size(); ++i) {
      (*out)[i] = place::KlDivergence(q_mean_, q_var_, route_->mean.data() + ids[i] * kDim,
                                      route_->variance.data() + ids[i] * kDim, kDim);
    }
    return absl::OkStatus();
  }

 private:
  const place::RouteIndex* index_;
  const Route* route_;
  const float *q_mean_, *q_var_;
};

void Bench(int64_t n, int scans) {
  Route route = MakeRoute(n, 11);
  place::RouteIndex index(kDim);
  std::vector<place::Place> batch;
  for (int64_t i = 0; i < n; ++i) {
    place::Place p;
    p.mean.assign(route.mean.begin() + i * kDim, route.mean.begin() + (i + 1) * kDim);
    p.variance.assign(route.variance.begin() + i * kDim, route.variance.begin() + (i + 1) * kDim);
    p.timestamp_us = route.places[i].timestamp_us;
    batch.push_back(std::move(p));
    if (batch.size() == 1000 || i + 1 == n) {
      (void)index.AddBatch(std::move(batch));
      batch.clear();
    }
  }
  auto track = std::make_shared<const seq::RouteTrack>(*seq::RouteTrack::Build(route.places));
  seq::TeachScorer teach = [&](int64_t a, const std::vector<int64_t>& ids, std::vector<float>* out) {
    IndexScorer s(&index, &route, route.mean.data() + a * kDim, route.variance.data() + a * kDim);
    return s.Score(ids, out);
  };
  auto model = seq::CalibrateObservation(*track, teach);
  if (!model.ok()) {
    std::printf("calibration failed: %s\n", std::string(model.status().message()).c_str());
    return;
  }
  auto filter = *seq::SequenceFilter::Create(track, *model, "bench");

  // The vehicle drives from place n/3 at one place per scan; its scans are noisy copies.
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0, 1);
  std::vector<float> qm(kDim), qv(kDim, 0.2f / kDim);
  std::vector<double> local_us, all_us;
  int counted = 0, tracking = 0;
  double scored = 0;
  const int warmup = 40;
  for (int k = 0; k < warmup + scans; ++k) {
    const int64_t at = n / 3 + k;
    for (int d = 0; d < kDim; ++d) qm[d] = route.mean[at * kDim + d] + 0.04f * g(rng);
    Normalise(qm.data());
    IndexScorer scorer(&index, &route, qm.data(), qv.data());
    seq::ScanInput in;
    in.route_id = "bench";
    in.timestamp_us = 5'000'000'000 + int64_t{250000} * k;
    const auto t0 = Clock::now();
    auto e = filter.Step(in, scorer);
    const double us = Us(t0);
    if (!e.ok() || k < warmup) continue;
    ++counted;
    all_us.push_back(us);
    tracking += e->state == seq::TrackState::kTracking;
    if (!e->global_search) {
      local_us.push_back(us);
      scored += e->scored_places;
    }
  }
  // The memoryless search for comparison, same queries' shape.
  place::SearchOptions o;
  o.top_k = 5;
  o.num_candidates = 25;
  std::vector<double> global;
  for (int k = 0; k < 50; ++k) {
    const float* q = route.mean.data() + ((n / 3 + k) % n) * kDim;
    const auto t0 = Clock::now();
    (void)index.Search(q, qv.data(), o);
    global.push_back(Us(t0));
  }
  // Medians: the machines these run on are shared, and a mean would time the neighbours.
  const double global_us = Median(global), local = Median(local_us);
  double stream = 0;
  for (double us : all_us) stream += us;
  stream /= std::max<size_t>(1, all_us.size());
  const size_t local_n = local_us.size();
  std::printf("%7lld places  global search (median) %9.1f us  | filter local step (median) %7.1f us"
              " (%5.1f places scored)  stream mean %8.1f us  | local/global %.4f  stream/global %.3f"
              "  tracking %d/%d  filter memory %zu B\n",
              static_cast<long long>(n), global_us, local, local_n ? scored / local_n : 0.0, stream,
              local / global_us, stream / global_us, tracking, counted, filter.MemoryBytes());
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::printf("== sequence filter per-scan cost vs global search (d = %d, KL, 1 thread)\n", kDim);
  Bench(1000, 160);
  Bench(10000, 160);
  if (!quick) Bench(100000, 160);
  return 0;
}
