// Named radar settings: parsing, their errors, the record that reads back, and that a
// setting changes what the radar renders.
#include "lib/sim/radar_settings.h"

#include <gtest/gtest.h>

#include <string>

#include "lib/sim/city.h"
#include "lib/sim/scene.h"

namespace radarplace::sim {
namespace {

TEST(RadarSettingsTest, AppliesNamedValues) {
  RadarConfig c;
  ASSERT_TRUE(ApplyRadarSetting("beam_width_deg=2.8", &c).ok());
  ASSERT_TRUE(ApplyRadarSetting("rays_per_azimuth=5", &c).ok());
  ASSERT_TRUE(ApplyRadarSetting("artefacts=false", &c).ok());
  EXPECT_EQ(c.beam_width_deg, 2.8);
  EXPECT_EQ(c.rays_per_azimuth, 5);
  EXPECT_FALSE(c.artefacts);
  EXPECT_EQ(c.azimuths, RadarConfig{}.azimuths);  // the layout cannot change
}

TEST(RadarSettingsTest, ErrorsNameTheSettingAndWhatWasExpected) {
  RadarConfig c;
  auto message = [&](const std::string& setting) {
    const absl::Status s = ApplyRadarSetting(setting, &c);
    EXPECT_FALSE(s.ok()) << setting;
    return std::string(s.message());
  };
  EXPECT_EQ(message("beam_width_deg"), "radar setting 'beam_width_deg': expected name=value");
  EXPECT_EQ(message("beam_width_deg=wide"),
            "radar setting beam_width_deg: expected a number in [0.1, 20], got 'wide'");
  EXPECT_EQ(message("rays_per_azimuth=2.5"),
            "radar setting rays_per_azimuth: expected a whole number in [1, 16], got '2.5'");
  EXPECT_EQ(message("speckle=yes"), "radar setting speckle: expected true or false, got 'yes'");
  EXPECT_NE(message("azimuths=200").find("unknown radar setting 'azimuths' (known: beam_width_deg, "),
            std::string::npos);
  EXPECT_NE(message("noise_floor_counts=nan").find("expected a number"), std::string::npos);
  EXPECT_EQ(c.beam_width_deg, RadarConfig{}.beam_width_deg);  // a refused setting changes nothing
}

TEST(RadarSettingsTest, TheRecordReadsBackExactly) {
  RadarConfig c;
  ASSERT_TRUE(ApplyRadarSetting("doppler_beta_s=0.0301", &c).ok());
  ASSERT_TRUE(ApplyRadarSetting("range_exponent=2.123456789012345", &c).ok());
  ASSERT_TRUE(ApplyRadarSetting("noise=false", &c).ok());
  const std::vector<std::string> record = RadarSettings(c);
  ASSERT_EQ(record.size(), 11u);
  EXPECT_EQ(record.front(), "beam_width_deg=1.8");
  RadarConfig back;
  for (const std::string& s : record) ASSERT_TRUE(ApplyRadarSetting(s, &back).ok()) << s;
  EXPECT_EQ(RadarSettings(back), record);
  EXPECT_EQ(back.range_exponent, 2.123456789012345);
  EXPECT_EQ(back.doppler_beta_s, 0.0301);
  EXPECT_FALSE(back.noise);
}

TEST(RadarSettingsTest, ALouderNoiseFloorRendersALouderScan) {
  const City city = City::Empty(120, 0.25, Material::kAsphalt);
  std::vector<DrivePose> poses(400);
  for (int a = 0; a < 400; ++a) poses[a] = {a * 625, {60, 60}, 0.0, 0.0};
  auto mean = [&](const RadarConfig& config) {
    const RadarModel model{config};
    RadarModel::Buffers buffers;
    const auto scan = model.RenderFromPoses(city, Scene{}, poses, 0, 7, &buffers);
    double sum = 0;
    for (int a = 0; a < scan.num_azimuths(); ++a) {
      for (int b = 2000; b < 3000; ++b) sum += scan.at(a, b);
    }
    return sum / (scan.num_azimuths() * 1000.0);
  };
  RadarConfig louder;
  ASSERT_TRUE(ApplyRadarSetting("noise_floor_counts=60", &louder).ok());
  // 24 counts (12 dB) more noise power, where only noise is (beyond the ground clutter).
  EXPECT_NEAR(mean(louder) - mean(RadarConfig{}), 24, 4);
}

}  // namespace
}  // namespace radarplace::sim
