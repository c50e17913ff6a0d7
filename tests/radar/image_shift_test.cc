#include "lib/radar/image_shift.h"

#include <vector>

#include <gtest/gtest.h>

namespace radarplace::radar {
namespace {

TEST(ImageShiftTest, MovesContentAndFillsWithZero) {
  // 3×3: content at (r, c) moves to (r + dy, c + dx).
  std::vector<float> image = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  ShiftImage(image.data(), 3, 1, -1);
  EXPECT_EQ(image, (std::vector<float>{0, 4, 5, 0, 7, 8, 0, 0, 0}));
  std::vector<float> same = {1, 2, 3, 4};
  ShiftImage(same.data(), 2, 0, 0);
  EXPECT_EQ(same, (std::vector<float>{1, 2, 3, 4}));
  std::vector<float> gone = {1, 2, 3, 4};
  ShiftImage(gone.data(), 2, 2, 0);
  EXPECT_EQ(gone, (std::vector<float>{0, 0, 0, 0}));
}

TEST(ImageShiftTest, WritesIntoAnotherBufferAndLeavesTheSourceAlone) {
  const std::vector<float> in = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::vector<float> out(9, -1.f);
  ShiftImage(in.data(), 3, -1, 0, out.data());
  EXPECT_EQ(out, (std::vector<float>{2, 3, 0, 5, 6, 0, 8, 9, 0}));
  EXPECT_EQ(in, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  ShiftImage(in.data(), 3, 0, 0, out.data());  // no move is a copy
  EXPECT_EQ(out, in);
}

}  // namespace
}  // namespace radarplace::radar
