// Writes the seed corpora (fuzz/corpus/<target>/): small valid inputs of each format,
// made by the project's own writers, from which libFuzzer mutates.
//   make_seeds <corpus dir>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <random>
#include <string>

#include "lib/place/route_index.h"
#include "lib/radar/oxford_png.h"
#include "lib/radar/png_file.h"
#include "radarplace/v1/scan.pb.h"

namespace fs = std::filesystem;
using namespace radarplace;

namespace {

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

radar::PolarScan SmallScan(int azimuths, int bins, uint32_t seed) {
  radar::PolarScan scan = radar::MakeEmptyScan(azimuths, bins, 0.0432, 1'000'000);
  std::mt19937 rng(seed);
  for (int a = 0; a < azimuths; ++a) {
    for (int b = 0; b < bins; ++b) scan.row(a)[b] = static_cast<uint8_t>(rng() % 256);
  }
  return scan;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds <corpus dir>\n");
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = fs::temp_directory_path() / "radarplace-seeds.png";
  int k = 0;
  for (auto [a, b] : {std::pair{4, 8}, std::pair{16, 24}, std::pair{400, 16}}) {
    radar::PolarScan scan = SmallScan(a, b, 1 + k);
    if (!radar::WriteOxfordScan(tmp.string(), scan).ok()) return 1;
    Write(out / "oxford_png" / ("scan" + std::to_string(k) + ".png"), ReadAll(tmp));
    // MulRan: range bins × azimuths, plain grey.
    if (!radar::internal::WriteGreyPngAtomically(tmp.string(), scan.row(0), b, a, 6).ok()) return 1;
    Write(out / "mulran_png" / ("scan" + std::to_string(k) + ".png"), ReadAll(tmp));

    v1::Scan wire;
    v1::PolarScan* polar = wire.mutable_polar();
    polar->set_timestamp_us(scan.timestamp_us);
    polar->set_num_azimuths(a);
    polar->set_num_bins(b);
    polar->set_range_resolution_m(1.0 + k);
    polar->set_power(std::string(reinterpret_cast<const char*>(scan.row(0)),
                                 static_cast<size_t>(a) * b));
    if (k == 1) {
      for (int i = 0; i < a; ++i) polar->add_azimuths_rad(scan.azimuths_rad[i]);
      polar->set_valid(std::string(a, '\1'));
    }
    Write(out / "scan_decoder" / ("polar" + std::to_string(k) + ".bin"), wire.SerializeAsString());
    ++k;
  }
  v1::Scan cartesian;
  cartesian.mutable_cartesian()->set_width(32);
  cartesian.mutable_cartesian()->set_metres_per_pixel(4.0);
  cartesian.mutable_cartesian()->set_pixels(std::string(32 * 32, '\x40'));
  Write(out / "scan_decoder" / "cartesian.bin", cartesian.SerializeAsString());

  for (int dim : {2, 8}) {
    place::RouteIndex index(dim);
    std::mt19937 rng(dim);
    std::normal_distribution<float> normal;
    for (int i = 0; i < 3; ++i) {
      place::Place p;
      p.mean.resize(dim);
      float nn = 0;
      for (float& v : p.mean) nn += (v = normal(rng)) * v;
      for (float& v : p.mean) v /= std::sqrt(nn);
      p.variance.assign(dim, 0.01f * (i + 1));
      p.timestamp_us = i * 250'000;
      p.pose = {1.0 * i, 2.0 * i, 0.1 * i};
      p.run = "run-" + std::to_string(i % 2);
      if (!index.Add(p).ok()) return 1;
    }
    Write(out / "route_index" / ("dim" + std::to_string(dim) + ".bin"), index.Serialize());
  }
  // One image of each search structure and of compact families, so mutations start
  // from every section the parser has.
  {
    std::mt19937 rng(5);
    std::normal_distribution<float> normal;
    std::vector<place::Place> places(60);
    std::vector<float> means;
    for (size_t i = 0; i < places.size(); ++i) {
      places[i].mean.resize(8);
      float nn = 0;
      for (float& v : places[i].mean) nn += (v = normal(rng)) * v;
      for (float& v : places[i].mean) v /= std::sqrt(nn);
      places[i].variance.assign(8, 0.02f);
      places[i].timestamp_us = int64_t(i) * 250'000;
      places[i].run = "r";
      means.insert(means.end(), places[i].mean.begin(), places[i].mean.end());
    }
    for (place::SearchKind kind : {place::SearchKind::kHnsw, place::SearchKind::kIvf}) {
      place::RouteIndexOptions o;
      o.search.kind = kind;
      place::RouteIndex index(8, o);
      if (!index.AddBatch(places).ok()) return 1;
      Write(out / "route_index" / (std::string(place::SearchKindName(kind)) + ".bin"),
            index.Serialize());
    }
    auto projection = place::FamilyProjection::Fit("seed-model", 8, means.data(), 60, {3, true});
    if (!projection.ok()) return 1;
    place::RouteIndexOptions o;
    o.model_id = "seed-model";
    o.projection = std::make_shared<const place::FamilyProjection>(*projection);
    auto compact = place::RouteIndex::Create(8, o);
    if (!compact.ok() || !compact->AddBatch(places).ok()) return 1;
    Write(out / "route_index" / "compact.bin", compact->Serialize());
  }
  fs::remove(tmp);
  return 0;
}
