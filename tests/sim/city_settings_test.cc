// Named city settings: parsing, their errors, the record that reads back, and that a
// setting changes the city that is generated.
#include "lib/sim/city_settings.h"

#include <gtest/gtest.h>

#include <string>

namespace radarplace::sim {
namespace {

TEST(CitySettingsTest, AppliesNamedValues) {
  CityConfig c;
  ASSERT_TRUE(ApplyCitySetting("block_m=120", &c).ok());
  ASSERT_TRUE(ApplyCitySetting("curved_fraction=0.6", &c).ok());
  ASSERT_TRUE(ApplyCitySetting("park_fraction=0.3", &c).ok());
  EXPECT_EQ(c.roads.block_m, 120);
  EXPECT_EQ(c.roads.curved_fraction, 0.6);
  EXPECT_EQ(c.park_fraction, 0.3);
  EXPECT_EQ(c.roads.extent_m, CityConfig{}.roads.extent_m);  // the preset's, not a setting
  EXPECT_TRUE(CheckCityConfig(c).ok());
}

TEST(CitySettingsTest, ErrorsNameTheSettingAndWhatWasExpected) {
  CityConfig c;
  auto message = [&](const std::string& setting) {
    const absl::Status s = ApplyCitySetting(setting, &c);
    EXPECT_FALSE(s.ok()) << setting;
    return std::string(s.message());
  };
  EXPECT_EQ(message("=3"), "city setting '=3': expected name=value");
  EXPECT_EQ(message("block_m=50"), "city setting block_m: expected a number in [100, 400], got '50'");
  EXPECT_EQ(message("jitter_m=near"), "city setting jitter_m: expected a number in [0, 40], got 'near'");
  EXPECT_NE(message("extent_m=3000").find("unknown city setting 'extent_m' (known: block_m, jitter_m, "),
            std::string::npos);
  EXPECT_EQ(c.roads.block_m, CityConfig{}.roads.block_m);  // a refused setting changes nothing

  ASSERT_TRUE(ApplyCitySetting("terrace_fraction=0.5", &c).ok());
  ASSERT_TRUE(ApplyCitySetting("commercial_fraction=0.5", &c).ok());
  const absl::Status sides = CheckCityConfig(c);
  EXPECT_EQ(sides.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(sides.message()).find("must be at most 1 (the rest are detached houses), got 1.26"),
            std::string::npos)
      << sides;
}

TEST(CitySettingsTest, TheRecordReadsBackExactly) {
  CityConfig c;
  ASSERT_TRUE(ApplyCitySetting("warp_m=12.345678901234567", &c).ok());
  ASSERT_TRUE(ApplyCitySetting("open_fraction=0", &c).ok());
  const std::vector<std::string> record = CitySettings(c);
  ASSERT_EQ(record.size(), 12u);
  EXPECT_EQ(record.front(), "block_m=165");
  CityConfig back;
  for (const std::string& s : record) ASSERT_TRUE(ApplyCitySetting(s, &back).ok()) << s;
  EXPECT_EQ(CitySettings(back), record);
  EXPECT_EQ(back.roads.warp_m, 12.345678901234567);
  EXPECT_EQ(back.open_fraction, 0);
}

// Shorter blocks make more junctions; streets lined only by parks hold far fewer
// buildings than the default mix.
TEST(CitySettingsTest, SettingsChangeTheGeneratedCity) {
  auto small = [](std::initializer_list<const char*> settings) {
    CityConfig c;
    c.roads.extent_m = 700;
    for (const char* s : settings) EXPECT_TRUE(ApplyCitySetting(s, &c).ok()) << s;
    EXPECT_TRUE(CheckCityConfig(c).ok());
    return City::Generate(c, 9);
  };
  auto buildings = [](const City& city) {
    const size_t n = static_cast<size_t>(city.grid().rows()) * city.grid().cols();
    size_t count = 0;
    for (size_t i = 0; i < n; ++i) count += city.grid().data()[i].material == Material::kBuilding;
    return static_cast<double>(count) / n;
  };
  const City plain = small({});
  const City short_blocks = small({"block_m=100"});
  EXPECT_GT(short_blocks.roads().nodes().size(), plain.roads().nodes().size() * 3 / 2);
  const City parks = small({"terrace_fraction=0", "commercial_fraction=0", "park_fraction=1",
                            "wall_fraction=0", "open_fraction=0"});
  EXPECT_LT(buildings(parks), 0.5 * buildings(plain));
}

}  // namespace
}  // namespace radarplace::sim
