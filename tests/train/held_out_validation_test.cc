// The validation pair a run given none holds out of its own forays, and the validator's
// rule that then lets the map (never the query) be a training foray.
#include "lib/train/held_out_validation.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "lib/radar/ground_truth.h"
#include "lib/train/validation.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::train {
namespace {

namespace fs = std::filesystem;

// An Oxford foray's index, ground truth and empty scan files (the chooser and
// Validator::Open decode no scan): `n` scans 5 m apart along +x from x0, at y, 0.25 s apart.
std::string WritePoses(const std::string& dir, int n, double x0, double y,
                       bool ground_truth = true) {
  fs::create_directories(dir + "/radar");
  std::ofstream index(dir + "/radar.timestamps");
  std::ofstream ins;
  if (ground_truth) {
    fs::create_directories(dir + "/gps");
    ins.open(dir + "/gps/ins.csv");
    ins << "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
           "velocity_north,velocity_east,velocity_down,roll,pitch,yaw\n";
  }
  for (int k = 0; k < n; ++k) {
    const int64_t ts = 1000000 + static_cast<int64_t>(k) * 250000;
    index << ts << " 1\n";
    std::ofstream(dir + "/radar/" + std::to_string(ts) + ".png");
    if (ground_truth) ins << ts << ",INS_SOLUTION_GOOD,0,0,0," << x0 + 5.0 * k << ',' << y << ",0,30U,0,0,0,0,0,0\n";
  }
  return dir;
}

class HeldOutValidationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = testing_util::ScratchDir("held_out_validation");
    road_ = WritePoses(root_ + "/road", 60, 0, 0);
    lane_ = WritePoses(root_ + "/lane", 60, 0, 1.5);          // the same road, a lane over
    half_ = WritePoses(root_ + "/half", 60, 150, 0);          // its second half, and on
    far_ = WritePoses(root_ + "/far", 60, 0, 400);            // another street
    no_poses_ = WritePoses(root_ + "/no_poses", 60, 0, 0, false);
  }
  std::string root_, road_, lane_, half_, far_, no_poses_;
};

// The maps chosen, as "dir near_scans" strings.
std::vector<std::string> Maps(const HeldOutValidation& h) {
  std::vector<std::string> out;
  for (const HeldOutMap& m : h.maps) out.push_back(m.dir + " " + std::to_string(m.near_scans));
  return out;
}

TEST_F(HeldOutValidationTest, HoldsOutTheDriveAnotherCoversBest) {
  std::string why;
  // `road` and `lane` cover each other's 60 scans, `half` 34 of `lane`'s (x 130..295);
  // `far` nothing, and `no_poses` cannot be scored. Of the tied drives the
  // later, `lane`, is held out, against the earlier of its best maps first, then `half`.
  auto chosen = ChooseHeldOutValidation({half_, road_, far_, lane_, no_poses_}, &why);
  ASSERT_TRUE(chosen.ok()) << chosen.status();
  ASSERT_TRUE(chosen->has_value()) << why;
  EXPECT_EQ((*chosen)->query, lane_);
  EXPECT_EQ((*chosen)->query_scans, 60);
  EXPECT_EQ(Maps(**chosen), (std::vector<std::string>{road_ + " 60", half_ + " 34"}));
  // Not the last drive when another is covered better: `half` is last, `lane` is held out.
  auto covered = ChooseHeldOutValidation({road_, lane_, far_, half_}, &why);
  ASSERT_TRUE(covered.ok() && covered->has_value()) << why;
  EXPECT_EQ((*covered)->query, lane_);
  EXPECT_EQ(Maps(**covered), (std::vector<std::string>{road_ + " 60", half_ + " 34"}));
  const std::string again = WritePoses(root_ + "/again", 60, 0, 0);  // `road` driven again
  auto tie = ChooseHeldOutValidation({again, road_, far_, half_}, &why);
  ASSERT_TRUE(tie.ok() && tie->has_value()) << why;
  EXPECT_EQ((*tie)->query, road_);
  EXPECT_EQ(Maps(**tie), (std::vector<std::string>{again + " 60", half_ + " 35"}));  // x 125..
  // At most three maps, the best covering first (ties: the earlier); under 20 scans none.
  const std::string other_lane = WritePoses(root_ + "/other_lane", 60, 0, -1.5);
  const std::string corner = WritePoses(root_ + "/corner", 60, 290, 10);  // x 290.., 10 m off
  auto many = ChooseHeldOutValidation({again, road_, half_, lane_, corner, other_lane}, &why);
  ASSERT_TRUE(many.ok() && many->has_value()) << why;
  EXPECT_EQ((*many)->query, other_lane);
  EXPECT_EQ(Maps(**many),
            (std::vector<std::string>{again + " 60", road_ + " 60", lane_ + " 60"}));
  auto few = ChooseHeldOutValidation({corner, road_, lane_}, &why);
  ASSERT_TRUE(few.ok() && few->has_value()) << why;
  EXPECT_EQ((*few)->query, lane_);
  EXPECT_EQ(Maps(**few), (std::vector<std::string>{road_ + " 60"}));  // `corner` reaches 6
}

TEST_F(HeldOutValidationTest, NoPairWithoutEnoughForaysOrOverlap) {
  std::string why;
  auto two = ChooseHeldOutValidation({road_, lane_, no_poses_}, &why);
  ASSERT_TRUE(two.ok()) << two.status();
  EXPECT_FALSE(two->has_value());
  EXPECT_EQ(why, "2 of the 3 training forays have ground truth; holding one out needs 3");
  // Three streets 400 m apart: no drive comes within 25 m of another.
  const std::string south = WritePoses(root_ + "/south", 60, 0, -400);
  auto apart = ChooseHeldOutValidation({road_, far_, south}, &why);
  ASSERT_TRUE(apart.ok()) << apart.status();
  EXPECT_FALSE(apart->has_value());
  EXPECT_EQ(why, "no training foray has 50 of its scans within 25 m of another's; the most: 0 "
                 "of the 60 scans of " + south + " near " + road_);
  // A short drive (x 120..175) and `half` (x 150..445) share 11 scans each way: under 50.
  const std::string short_road = WritePoses(root_ + "/short_road", 12, 120, 0);
  auto little = ChooseHeldOutValidation({short_road, far_, half_}, &why);
  ASSERT_TRUE(little.ok()) << little.status();
  EXPECT_FALSE(little->has_value());
  EXPECT_NE(why.find("the most: 11 of the 60 scans of " + half_ + " near " + short_road),
            std::string::npos)
      << why;
  auto missing = ChooseHeldOutValidation({road_, root_ + "/nowhere", lane_}, &why);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(std::string(missing.status().message()).find("nowhere"), std::string::npos);
}

TEST_F(HeldOutValidationTest, OnlyTheMapMayBeATrainingForay) {
  const std::vector<std::string> training = {road_, half_};
  EXPECT_FALSE(Validator::Open(road_, lane_, training).ok());
  auto held_out = Validator::Open({road_}, {lane_}, training, /*maps_may_train=*/true);
  EXPECT_TRUE(held_out.ok()) << held_out.status();
  auto query_trained = Validator::Open({lane_}, {road_}, training, /*maps_may_train=*/true);
  ASSERT_FALSE(query_trained.ok());
  EXPECT_NE(std::string(query_trained.status().message())
                .find(road_ + " is also a training foray; validate on a query drive"),
            std::string::npos)
      << query_trained.status();
}

}  // namespace
}  // namespace radarplace::train
