// Forays end to end: the test pair's special stretches (from ground truth), the
// Oxford layout read back by radar::Foray, byte-identical output for a seed
// regardless of thread count, and the `tiny` preset's full output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lib/radar/foray.h"
#include "lib/sim/random.h"
#include "lib/sim/scenario.h"
#include "nlohmann/json.hpp"

namespace radarplace::sim {
namespace {
namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string dir = testing::TempDir() + "/sim_forays_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Per query pose: heading difference to and lateral offset from the nearest map pose.
struct Relation {
  double distance, heading_diff, lateral;
};
std::vector<Relation> RelateToMap(const std::vector<radar::Pose2D>& query, const std::vector<radar::Pose2D>& map) {
  std::vector<Relation> out;
  for (const auto& q : query) {
    const radar::Pose2D* best = nullptr;
    double best_d = 1e30;
    for (const auto& m : map) {
      const double d = std::hypot(q.x - m.x, q.y - m.y);
      if (d < best_d) {
        best_d = d;
        best = &m;
      }
    }
    const double dh = std::abs(Wrap(q.yaw - best->yaw));
    // Signed offset of the query to the right of the map's heading.
    const double lateral = -(q.x - best->x) * std::sin(best->yaw) + (q.y - best->y) * std::cos(best->yaw);
    out.push_back({best_d, dh, lateral});
  }
  return out;
}

class ForaysTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    preset_ = new SimulationPreset(*PresetByName("tiny"));
    city_ = new City(MakeCity(*preset_, 5));
    model_ = new RadarModel(RadarConfig{});
  }
  static void TearDownTestSuite() {
    delete model_;
    delete city_;
    delete preset_;
  }
  static SimulationPreset* preset_;
  static City* city_;
  static RadarModel* model_;
};
SimulationPreset* ForaysTest::preset_ = nullptr;
City* ForaysTest::city_ = nullptr;
RadarModel* ForaysTest::model_ = nullptr;

std::vector<radar::Pose2D> ScanPoses(const ForayPlan& plan, const RadarModel& model) {
  std::vector<radar::Pose2D> poses;
  for (int k = 0; k < plan.num_scans; ++k) {
    const DrivePose p = plan.drive.PoseAt(plan.SweepStartUs(k, model) + model.SweepUs() / 2);
    poses.push_back({p.position.x, p.position.y, p.yaw});
  }
  return poses;
}

TEST_F(ForaysTest, QueryHasReversedAndOtherLaneStretches) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto plans = PlanForays(*city_, *preset_, seed, *model_);
    ASSERT_EQ(plans.size(), 4u);
    const ForayPlan& map = plans[2];
    const ForayPlan& query = plans[3];
    ASSERT_EQ(map.role, "map");
    ASSERT_EQ(query.role, "query");
    EXPECT_GE(map.num_scans, 36);
    EXPECT_GE(query.num_scans, 36);
    const auto rel = RelateToMap(ScanPoses(query, *model_), ScanPoses(map, *model_));
    int reversed = 0, other_lane = 0, same_way = 0;
    for (const auto& r : rel) {
      if (r.distance > 8) continue;
      if (r.heading_diff > 2.6) ++reversed;
      if (r.heading_diff < 0.5) {
        ++same_way;
        if (r.lateral > 2.6 && r.lateral < 5.5) ++other_lane;  // keep-left map, query on the right
      }
    }
    const int n = query.num_scans;
    EXPECT_GE(reversed, n / 8) << "seed " << seed << ": about a fifth driven backwards";
    EXPECT_LE(reversed, n / 3) << "seed " << seed;
    EXPECT_GE(other_lane, n / 20) << "seed " << seed << ": a stretch in the other lane";
    EXPECT_GE(same_way, n / 2) << "seed " << seed;
  }
}

// The query drives the map's route and nothing else. Benchmark seed 9595 is a city where
// the map's scans end near the end of the route: the route was once cut "to" a point
// past its end, which appended points at the city's origin, and the query drove 600 m
// straight through blocks towards it.
TEST(ForaysBenchmarkTest, TheQueryStaysOnTheMapsRoute) {
  const SimulationPreset preset = *PresetByName("benchmark");
  const RadarModel model{RadarConfig{}};
  for (uint64_t seed : {9595u, 9494u}) {
    const City city = MakeCity(preset, seed);
    const auto plans = PlanForays(city, preset, seed, model);
    const ForayPlan& map = plans[plans.size() - 2];
    const ForayPlan& query = plans.back();
    ASSERT_EQ(map.role, "map");
    ASSERT_EQ(query.role, "query");
    const auto rel = RelateToMap(ScanPoses(query, model), ScanPoses(map, model));
    double farthest = 0;
    for (const auto& r : rel) farthest = std::max(farthest, r.distance);
    // A lane and a half beside the map at most (the other-lane stretch, the U-turn).
    EXPECT_LT(farthest, 12.0) << "seed " << seed;
  }
}

TEST_F(ForaysTest, TrainingForaysIdleAtJunctions) {
  const auto plans = PlanForays(*city_, *preset_, 4, *model_);
  for (int i = 0; i < preset_->train_forays; ++i) {
    EXPECT_EQ(plans[i].role, "train");
    EXPECT_EQ(plans[i].num_scans, preset_->train_scans);
    int stationary = 0;
    for (const auto& p : plans[i].drive.poses()) stationary += p.speed < 0.01;
    EXPECT_GE(stationary, 50) << "at least a second of idling (50 Hz) in " << plans[i].name;
  }
}

TEST_F(ForaysTest, ForaysReadBackWithTheOxfordReader) {
  auto plans = PlanForays(*city_, *preset_, 6, *model_);
  for (auto& p : plans) p.num_scans = 2;
  const std::string dir = FreshDir("readback");
  ASSERT_TRUE(WriteForays(dir, plans, *city_, *model_, 2, false).ok());
  for (const auto& plan : plans) {
    auto foray = radar::Foray::Open(dir + "/" + plan.name);
    ASSERT_TRUE(foray.ok()) << plan.name << ": " << foray.status();
    EXPECT_EQ(foray->format(), radar::ForayFormat::kOxford);
    ASSERT_EQ(foray->size(), 2u);
    ASSERT_TRUE(foray->has_ground_truth());
    for (size_t k = 0; k < 2; ++k) {
      const DrivePose truth = plan.drive.PoseAt(foray->timestamps_us()[k]);
      EXPECT_NEAR(foray->poses()[k].x, kUtmNorthingOrigin + truth.position.x, 0.02);
      EXPECT_NEAR(foray->poses()[k].y, kUtmEastingOrigin + truth.position.y, 0.02);
      EXPECT_NEAR(Wrap(foray->poses()[k].yaw - truth.yaw), 0.0, 1e-3);
    }
    auto scan = foray->ReadScan(1);
    ASSERT_TRUE(scan.ok()) << scan.status();
    RadarModel::Buffers buffers;
    const auto rendered = model_->Render(*city_, plan.scene, plan.drive, plan.SweepStartUs(1, *model_),
                                         DeriveSeed(plan.seed, 1), &buffers);
    EXPECT_EQ(scan->power, rendered.power);
    EXPECT_EQ(scan->azimuth_timestamps_us, rendered.azimuth_timestamps_us);
    EXPECT_EQ(scan->num_bins, radar::kOxfordBins);
  }
  // The INS header is the dataset's, exactly.
  std::ifstream ins(dir + "/map/gps/ins.csv");
  std::string header;
  std::getline(ins, header);
  EXPECT_EQ(header,
            "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
            "velocity_north,velocity_east,velocity_down,roll,pitch,yaw");
  std::ifstream stamps(dir + "/map/radar.timestamps");
  int64_t ts;
  int chunk;
  ASSERT_TRUE(stamps >> ts >> chunk);
  EXPECT_EQ(chunk, 0);
}

// A world simulated without its training forays (simulate --train-forays 0, for a
// world only evaluated on) has the very map and query the whole world has.
TEST_F(ForaysTest, MapAndQueryDoNotDependOnTheTrainingForays) {
  const auto all = PlanForays(*city_, *preset_, 12, *model_);
  SimulationPreset none = *preset_;
  none.train_forays = 0;
  const auto test_only = PlanForays(*city_, none, 12, *model_);
  ASSERT_EQ(test_only.size(), 2u);
  ASSERT_EQ(all.size(), static_cast<size_t>(preset_->train_forays) + 2);
  for (size_t k = 0; k < 2; ++k) {
    const ForayPlan& a = all[all.size() - 2 + k];
    const ForayPlan& b = test_only[k];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.num_scans, b.num_scans);
    ASSERT_EQ(a.drive.poses().size(), b.drive.poses().size());
    for (size_t i = 0; i < a.drive.poses().size(); ++i) {
      ASSERT_EQ(a.drive.poses()[i].position.x, b.drive.poses()[i].position.x) << a.name << " " << i;
      ASSERT_EQ(a.drive.poses()[i].position.y, b.drive.poses()[i].position.y) << a.name << " " << i;
    }
    EXPECT_EQ(a.scene.parked.size(), b.scene.parked.size());
    EXPECT_EQ(a.scene.foliage, b.scene.foliage);
  }
}

TEST_F(ForaysTest, SameSeedSameBytesWhateverTheThreadCount) {
  auto plans = PlanForays(*city_, *preset_, 8, *model_);
  plans.erase(plans.begin() + 1, plans.end() - 1);  // one training foray and the query
  for (auto& p : plans) p.num_scans = 3;
  const std::string one = FreshDir("one"), two = FreshDir("two");
  ASSERT_TRUE(WriteForays(one, plans, *city_, *model_, 1, false).ok());
  ASSERT_TRUE(WriteForays(two, plans, *city_, *model_, 2, false).ok());
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(one)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), one);
    ASSERT_TRUE(fs::exists(fs::path(two) / rel)) << rel;
    EXPECT_EQ(ReadBytes(entry.path()), ReadBytes(fs::path(two) / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 2 * (3 + 2));  // per foray: 3 PNGs, radar.timestamps, ins.csv
  // A different seed plans different forays.
  auto other = PlanForays(*city_, *preset_, 9, *model_);
  EXPECT_NE(other[0].drive.poses().front().position.x, plans[0].drive.poses().front().position.x);
}

TEST(SimulateTest, TinyPresetWritesTheAgreedLayout) {
  const std::string dir = FreshDir("tiny");
  SimulationOptions options;
  options.out_dir = dir;
  options.preset = *PresetByName("tiny");
  options.seed = 3;
  options.threads = 2;
  options.show_progress = false;
  auto summary = Simulate(options);
  ASSERT_TRUE(summary.ok()) << summary.status();
  for (const char* name : {"train-00", "train-01", "map", "query"}) {
    auto foray = radar::Foray::Open(dir + "/" + name);
    ASSERT_TRUE(foray.ok()) << name << ": " << foray.status();
    EXPECT_GE(foray->size(), 36u) << name;
    EXPECT_TRUE(foray->has_ground_truth());
  }
  EXPECT_GT(fs::file_size(dir + "/world.png"), 10000u);
  std::ifstream in(dir + "/simulation.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["preset"], "tiny");
  EXPECT_EQ(j["seed"], 3);
  ASSERT_EQ(j["forays"].size(), 4u);
  EXPECT_EQ(j["forays"][3]["name"], "query");
  EXPECT_GT(j["forays"][3]["reversed_scans"].get<int>(), 0);
  EXPECT_GT(j["forays"][3]["other_lane_scans"].get<int>(), 0);
  // Ground truth read back from disk shows the reversed stretch too.
  auto map = radar::Foray::Open(dir + "/map");
  auto query = radar::Foray::Open(dir + "/query");
  ASSERT_TRUE(map.ok() && query.ok());
  int reversed = 0;
  for (const auto& r : RelateToMap(query->poses(), map->poses())) reversed += r.distance < 8 && r.heading_diff > 2.6;
  EXPECT_GE(reversed, static_cast<int>(query->size()) / 8);
  EXPECT_EQ(static_cast<int>(query->size()), j["forays"][3]["scans"].get<int>());
  // The radar and city settings that made the world, as ApplyRadarSetting and
  // ApplyCitySetting read them back.
  EXPECT_EQ(j["radar"].size(), 11u);
  ASSERT_EQ(j["city"].size(), 12u);
  EXPECT_EQ(j["city"][0], "block_m=165");
}

TEST(SimulateTest, RefusesStreetSidesThatLeaveNoRoomForHouses) {
  SimulationOptions options;
  options.out_dir = FreshDir("too_many_sides");
  options.preset = *PresetByName("tiny");
  options.city.terrace_fraction = 0.9;
  const absl::Status s = Simulate(options).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(s.message()).find("must be at most 1"), std::string::npos) << s;
  EXPECT_FALSE(fs::exists(options.out_dir + "/simulation.json"));
}

}  // namespace
}  // namespace radarplace::sim
