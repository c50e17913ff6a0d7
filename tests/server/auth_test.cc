#include "server/auth.h"

#include <gtest/gtest.h>

namespace radarplace::server {
namespace {

TEST(TokenTableTest, ParsesRolesCommentsAndBlankLines) {
  auto table = TokenTable::Parse(
      "# fleet tokens\n"
      "vehicle-token-1 vehicle car7\n"
      "\n"
      "operator-token-1 operator   ops  # the control room\n",
      "inline");
  ASSERT_TRUE(table.ok()) << table.status();
  EXPECT_TRUE(table->enabled());
  EXPECT_EQ(table->size(), 2u);
}

TEST(TokenTableTest, RejectsUnknownRoleNamingTheLine) {
  auto table = TokenTable::Parse("good-token-1 vehicle\nbad-token-22 admin\n", "t.txt");
  ASSERT_FALSE(table.ok());
  EXPECT_EQ(table.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(table.status().message().find("t.txt line 2"), std::string::npos);
  EXPECT_NE(table.status().message().find("admin"), std::string::npos);
}

TEST(TokenTableTest, RejectsShortDuplicateAndEmpty) {
  EXPECT_FALSE(TokenTable::Parse("short vehicle\n", "t").ok());
  EXPECT_FALSE(TokenTable::Parse("same-token-1 vehicle\nsame-token-1 operator\n", "t").ok());
  EXPECT_FALSE(TokenTable::Parse("# nothing\n", "t").ok());
  EXPECT_FALSE(TokenTable::Parse("a-token-here vehicle name extra\n", "t").ok());
  EXPECT_EQ(TokenTable::Load("/nonexistent/tokens").status().code(), absl::StatusCode::kNotFound);
}

TEST(TokenTableTest, DisabledTableAdmitsEveryone) {
  TokenTable open;
  EXPECT_FALSE(open.enabled());
}

}  // namespace
}  // namespace radarplace::server
