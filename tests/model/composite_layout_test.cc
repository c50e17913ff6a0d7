// Composite models, the parts that need no network (lib/model/composite_embedder.h): the
// layout of the members on the composite's pixels, the composite's id, the images each
// member sees, and the manifest's member list.
#include "lib/model/composite_embedder.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lib/model/model_manifest.h"
#include "lib/radar/cartesian.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::model {
namespace {

ModelInfo Info(int width, double mpp, int dim, const std::string& id) {
  ModelInfo info;
  info.width = width;
  info.metres_per_pixel = mpp;
  info.dim = dim;
  info.model_id = id;
  return info;
}

TEST(CompositeLayoutTest, CentresEveryMemberOnTheFinestPixels) {
  // 128 px of 1 m (±64 m) and 128 px of 2 m (±128 m): the composite is 256 px of 1 m.
  auto layout = PlanComposite({Info(128, 1.0, 256, "a"), Info(128, 2.0, 64, "b")});
  ASSERT_TRUE(layout.ok()) << layout.status();
  EXPECT_EQ(layout->width, 256);
  EXPECT_DOUBLE_EQ(layout->metres_per_pixel, 1.0);
  EXPECT_EQ(layout->dim, 320);
  ASSERT_EQ(layout->members.size(), 2u);
  EXPECT_EQ(layout->members[0].factor, 1);
  EXPECT_EQ(layout->members[0].offset, 64);
  EXPECT_EQ(layout->members[1].factor, 2);
  EXPECT_EQ(layout->members[1].offset, 0);
  // The finest member need not come first.
  layout = PlanComposite({Info(32, 3.0, 4, "a"), Info(24, 1.5, 4, "b")});
  ASSERT_TRUE(layout.ok()) << layout.status();
  EXPECT_EQ(layout->width, 64);
  EXPECT_DOUBLE_EQ(layout->metres_per_pixel, 1.5);
  EXPECT_EQ(layout->members[0].offset, 0);
  EXPECT_EQ(layout->members[1].offset, 20);
}

TEST(CompositeLayoutTest, RefusesWhatCannotBeLaidOut) {
  auto one = PlanComposite({Info(128, 1.0, 8, "a")});
  EXPECT_NE(one.status().message().find("at least 2 members, got 1"), std::string::npos)
      << one.status();
  auto fraction = PlanComposite({Info(128, 1.0, 8, "a"), Info(128, 1.5, 8, "bb")});
  EXPECT_NE(fraction.status().message().find("member 2 (model bb): metres_per_pixel 1.5 is not "
                                             "a whole multiple"),
            std::string::npos)
      << fraction.status();
  // 127 px in a 128-px composite leaves one pixel that cannot be split between sides.
  auto odd = PlanComposite({Info(127, 1.0, 8, "a"), Info(64, 2.0, 8, "b")});
  EXPECT_NE(odd.status().message().find("member 1 (model a): its field of 127 pixels cannot be "
                                        "centred in the composite's 128"),
            std::string::npos)
      << odd.status();
  auto twice = PlanComposite({Info(128, 1.0, 8, "a"), Info(128, 1.0, 8, "a")});
  EXPECT_NE(twice.status().message().find(
                "member 2 (model a): the same model on the same input as member 1"),
            std::string::npos)
      << twice.status();
  // The same weights at another scale are another member (an untrained baseline).
  EXPECT_TRUE(PlanComposite({Info(128, 1.0, 8, "a"), Info(128, 2.0, 8, "a")}).ok());
  // 128 px of 0.0001 m and 128 px of 1 m would need 1,280,000-px images.
  auto huge = PlanComposite({Info(128, 0.0001, 8, "a"), Info(128, 1.0, 8, "b")});
  EXPECT_NE(huge.status().message().find("at most 4096x can be laid out"), std::string::npos)
      << huge.status();
  auto wide = PlanComposite({Info(2048, 1.0, 8, "a"), Info(2048, 4.0, 8, "b")});
  EXPECT_NE(wide.status().message().find("images of 8192 pixels; at most 4096"),
            std::string::npos)
      << wide.status();
}

TEST(CompositeLayoutTest, ModelIdDependsOnTheMembersAndTheirOrder) {
  const auto ab = CompositeModelId({Info(1, 1, 1, "ab"), Info(1, 1, 1, "c")});
  EXPECT_EQ(ab.size(), 16u);
  EXPECT_EQ(ab, CompositeModelId({Info(1, 1, 1, "ab"), Info(1, 1, 1, "c")}));
  EXPECT_NE(ab, CompositeModelId({Info(1, 1, 1, "a"), Info(1, 1, 1, "bc")}));
  EXPECT_NE(ab, CompositeModelId({Info(1, 1, 1, "c"), Info(1, 1, 1, "ab")}));
  // Members of distinct weights are named by their ids alone; where weights repeat, the
  // repeated member's scale and width tell the composites apart.
  EXPECT_EQ(ab, CompositeModelId({Info(9, 3, 1, "ab"), Info(5, 2, 1, "c")}));
  const auto two = CompositeModelId({Info(128, 1, 8, "a"), Info(128, 2, 8, "a")});
  EXPECT_NE(two, CompositeModelId({Info(128, 1, 8, "a"), Info(128, 4, 8, "a")}));
  EXPECT_NE(two, CompositeModelId({Info(128, 1, 8, "a"), Info(64, 2, 8, "a")}));
  EXPECT_EQ(two, CompositeModelId({Info(128, 1, 8, "a"), Info(128, 2, 8, "a")}));
}

TEST(MemberImagesTest, CropsTheCentreAndAveragesBlocks) {
  // Two 4×4 images, pixel value = 10·row + col (+100 for the second).
  std::vector<float> images(2 * 16);
  for (int i = 0; i < 2; ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) images[i * 16 + r * 4 + c] = 100.f * i + 10.f * r + c;
  std::vector<float> out(2 * 4);
  MemberImages(images.data(), 2, 4, {.factor = 1, .offset = 1, .width = 2, .dim = 1}, out.data());
  EXPECT_EQ(out, (std::vector<float>{11, 12, 21, 22, 111, 112, 121, 122}));
  MemberImages(images.data(), 2, 4, {.factor = 2, .offset = 0, .width = 2, .dim = 1}, out.data());
  // Block (0,0) = {0, 1, 10, 11} → 5.5; (0,1) = {2, 3, 12, 13} → 7.5; and so on.
  EXPECT_EQ(out, (std::vector<float>{5.5f, 7.5f, 25.5f, 27.5f, 105.5f, 107.5f, 125.5f, 127.5f}));
  // Blocks of 2 from an offset: a 6×6 image's centre 4×4 as 2×2.
  std::vector<float> six(36);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) six[r * 6 + c] = 10.f * r + c;
  std::vector<float> centre(4);
  MemberImages(six.data(), 1, 6, {.factor = 2, .offset = 1, .width = 2, .dim = 1}, centre.data());
  // Block (0,0) = rows 1–2, columns 1–2 = {11, 12, 21, 22} → 16.5.
  EXPECT_EQ(centre, (std::vector<float>{16.5f, 18.5f, 36.5f, 38.5f}));
}

// The layout's crop and averaging agree with the Cartesian conversion itself: the centre
// of 256 px of 1 m is 128 px of 1 m exactly, and its 2×2 averages are 128 px of 2 m up
// to bilinear sampling of a smooth scan.
TEST(MemberImagesTest, MatchTheCartesianConversionAtEachMembersPixelSize) {
  const int azimuths = 400, bins = 3768;
  std::vector<uint8_t> power(static_cast<size_t>(azimuths) * bins);
  for (int a = 0; a < azimuths; ++a)
    for (int b = 0; b < bins; ++b)
      power[static_cast<size_t>(a) * bins + b] = static_cast<uint8_t>(
          127 + 100 * std::sin(b / 60.0) * std::cos(3 * 2 * M_PI * a / azimuths));
  auto convert = [&](int width, double mpp) {
    radar::PolarToCartesian p2c({width, mpp}, azimuths, bins, 0.0438);
    std::vector<float> out(static_cast<size_t>(width) * width);
    p2c.Convert(power.data(), bins, out.data());
    return out;
  };
  const auto composite = convert(256, 1.0);
  auto layout = PlanComposite({Info(128, 1.0, 8, "fine"), Info(128, 2.0, 8, "wide")});
  ASSERT_TRUE(layout.ok());
  std::vector<float> fine(128 * 128), wide(128 * 128);
  MemberImages(composite.data(), 1, 256, layout->members[0], fine.data());
  MemberImages(composite.data(), 1, 256, layout->members[1], wide.data());
  EXPECT_EQ(fine, convert(128, 1.0));
  const auto direct = convert(128, 2.0);
  double diff = 0, level = 0;
  for (size_t i = 0; i < direct.size(); ++i) {
    diff += std::abs(wide[i] - direct[i]);
    level += std::abs(direct[i]);
  }
  EXPECT_LT(diff / level, 0.01) << "mean |averaged − rendered| / mean level";
  EXPECT_GT(level, 0);
  // And a member off by one pixel would not match: the check can fail.
  std::vector<float> shifted(128 * 128);
  MemberImages(composite.data(), 1, 256, {.factor = 1, .offset = 63, .width = 128, .dim = 8},
               shifted.data());
  EXPECT_NE(shifted, convert(128, 1.0));
}

TEST(CompositeManifestTest, MembersMustBeSubFolderNames) {
  const std::string dir = testing_util::ScratchDir("composite-manifest");
  ModelManifest m;
  m.runtime = "composite";
  m.weights_file.clear();
  m.info = Info(64, 1.0, 16, "x");
  for (const auto& [members, expected] :
       std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"member-1"}, "needs 'members' to name at least 2 folders, got 1"},
           {{"member-1", "../elsewhere"}, "members: expected a sub-folder name, got '../elsewhere'"},
           {{"member-1", ".."}, "got '..'"},
       }) {
    m.members = members;
    ASSERT_TRUE(WriteManifest(dir, m).ok());
    auto read = ReadManifest(dir);
    EXPECT_NE(read.status().message().find(expected), std::string::npos) << read.status();
  }
  m.members.clear();
  ASSERT_TRUE(WriteManifest(dir, m).ok());
  EXPECT_NE(ReadManifest(dir).status().message().find("missing field 'members'"),
            std::string::npos);
}

}  // namespace
}  // namespace radarplace::model
