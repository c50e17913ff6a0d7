// The generated city: deterministic, connected, irregular, with every kind of object.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "lib/sim/city.h"
#include "lib/sim/drive.h"

namespace radarplace::sim {
namespace {

CityConfig SmallCity() {
  CityConfig c;
  c.roads.extent_m = 600;
  return c;
}

TEST(CityTest, SameSeedSameCity) {
  const City a = City::Generate(SmallCity(), 42), b = City::Generate(SmallCity(), 42), c = City::Generate(SmallCity(), 43);
  ASSERT_EQ(a.grid().rows(), b.grid().rows());
  size_t same_ab = 0, same_ac = 0, n = static_cast<size_t>(a.grid().rows()) * a.grid().cols();
  for (size_t i = 0; i < n; ++i) {
    same_ab += a.grid().data()[i].material == b.grid().data()[i].material && a.grid().data()[i].normal == b.grid().data()[i].normal;
    same_ac += a.grid().data()[i].material == c.grid().data()[i].material;
  }
  EXPECT_EQ(same_ab, n);
  EXPECT_LT(same_ac, n * 95 / 100);
  EXPECT_EQ(a.points().size(), b.points().size());
  EXPECT_EQ(a.parking().size(), b.parking().size());
}

TEST(CityTest, HasEveryKindOfObjectInPlausibleAmounts) {
  const City city = City::Generate(SmallCity(), 7);
  std::map<Material, size_t> count;
  const size_t n = static_cast<size_t>(city.grid().rows()) * city.grid().cols();
  for (size_t i = 0; i < n; ++i) ++count[city.grid().data()[i].material];
  auto fraction = [&](Material m) { return static_cast<double>(count[m]) / n; };
  EXPECT_GT(fraction(Material::kAsphalt), 0.05);
  EXPECT_GT(fraction(Material::kBuilding), 0.04);
  EXPECT_LT(fraction(Material::kBuilding), 0.5);
  for (Material m : {Material::kBuildingCorner, Material::kKerb, Material::kFence, Material::kHedge,
                     Material::kFoliage, Material::kTrunk, Material::kPavement}) {
    EXPECT_GT(count[m], 100u) << MaterialName(m);
  }
  EXPECT_GT(city.points().size(), 50u) << "lamp posts and trunks";
  EXPECT_GT(city.parking().size(), 20u);
}

TEST(RoadNetworkTest, ConnectedIrregularAndWithVariedJunctions) {
  RoadNetworkConfig config;  // full 1.5 km city
  const RoadNetwork net = RoadNetwork::Generate(config, 11);
  std::set<size_t> degrees;
  int roundabouts = 0;
  for (const auto& n : net.nodes()) {
    degrees.insert(n.edges.size());
    roundabouts += n.roundabout_radius > 0;
  }
  EXPECT_TRUE(degrees.count(2) + degrees.count(3) > 0) << "T-junctions or bends";
  EXPECT_TRUE(degrees.count(4) > 0);
  EXPECT_GT(roundabouts, 0);
  int curved = 0;
  for (const auto& e : net.edges()) {
    const double chord = (e.centreline.back() - e.centreline.front()).Norm();
    curved += e.length() > 1.04 * chord;
  }
  EXPECT_GT(curved, 5);
  // Every node reachable from node 0.
  for (size_t k = 1; k < net.nodes().size(); ++k) {
    EXPECT_FALSE(net.ShortestRoute(0, static_cast<int>(k)).empty()) << k;
  }
  const auto loop = net.Loop(net.NearestNode({750, 750}), 1500, 3);
  ASSERT_FALSE(loop.empty());
  EXPECT_EQ(net.EndNode(loop, net.NearestNode({750, 750})), net.NearestNode({750, 750}));
}

TEST(DriveTest, IdlesAtStopsAndSlowsInBends) {
  DriveSpec spec;
  for (int i = 0; i <= 100; ++i) spec.path.push_back({static_cast<double>(i), 0.0});
  for (int i = 1; i <= 100; ++i) spec.path.push_back({100.0, static_cast<double>(i)});  // 90° corner
  spec.speed_limit.assign(spec.path.size(), 12.0);
  spec.stops.push_back({50, 3.0});
  const Drive drive = Drive::Build(spec);
  int idle = 0;
  double corner_speed = 1e9, max_speed = 0;
  for (const auto& p : drive.poses()) {
    idle += p.speed == 0.0;
    max_speed = std::max(max_speed, p.speed);
    if ((p.position - Vec2{100, 0}).Norm() < 1.0) corner_speed = std::min(corner_speed, p.speed);
  }
  EXPECT_NEAR(idle, 150, 2) << "3 s at 50 Hz";
  EXPECT_LE(max_speed, 12.0 + 1e-9);
  EXPECT_LT(corner_speed, 4.0);
  EXPECT_EQ(drive.poses()[1].timestamp_us - drive.poses()[0].timestamp_us, 20000);
}

}  // namespace
}  // namespace radarplace::sim
