#include "lib/common/arg_parser.h"

#include <gtest/gtest.h>

namespace radarplace {
namespace {

ArgParser MakeParser() {
  ArgParser p("radarplace train", "Trains a model.");
  p.List("train", "FORAY", "training forays", /*required=*/true)
      .Option("strategy", "NAME", "batch strategy", "vTR2")
      .Option("out", "DIR", "output folder", "", /*required=*/true)
      .Option("steps", "N", "steps", "100")
      .Flag("resume", "resume from the last checkpoint");
  return p;
}

TEST(ArgParserTest, ParsesOptionsListsFlagsAndDefaults) {
  ArgParser p = MakeParser();
  ASSERT_TRUE(p.Parse({"--train", "a", "b", "--out=x", "--resume", "--steps", "7"}).ok());
  EXPECT_EQ(p.GetList("train"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(p.Get("out"), "x");
  EXPECT_EQ(p.Get("strategy"), "vTR2");
  EXPECT_TRUE(p.GetBool("resume"));
  EXPECT_EQ(*p.GetInt("steps"), 7);
}

TEST(ArgParserTest, RejectsUnknownMissingAndMalformed) {
  {
    ArgParser p = MakeParser();
    auto s = p.Parse({"--train", "a", "--out", "x", "--stratgy", "vT"});
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("--stratgy"), std::string::npos);
  }
  {
    ArgParser p = MakeParser();
    auto s = p.Parse({"--train", "a"});
    EXPECT_NE(s.message().find("--out"), std::string::npos);
  }
  {
    ArgParser p = MakeParser();
    auto s = p.Parse({"--train", "a", "--out"});
    EXPECT_FALSE(s.ok());
  }
  {
    ArgParser p = MakeParser();
    ASSERT_TRUE(p.Parse({"--train", "a", "--out", "x", "--steps", "many"}).ok());
    EXPECT_FALSE(p.GetInt("steps").ok());
  }
}

TEST(ArgParserTest, HelpAndPositionals) {
  ArgParser p("radarplace info", "Describes a foray.");
  p.Positional("FORAY", "foray folder");
  EXPECT_FALSE(p.Parse(std::vector<std::string>{}).ok());
  ASSERT_TRUE(p.Parse({"--help"}).ok());
  EXPECT_TRUE(p.help_requested());
  EXPECT_NE(p.Usage().find("FORAY"), std::string::npos);
  ArgParser q("radarplace info", "Describes a foray.");
  q.Positional("FORAY", "foray folder");
  ASSERT_TRUE(q.Parse({"/data/f"}).ok());
  EXPECT_EQ(q.Get("FORAY"), "/data/f");
}

}  // namespace
}  // namespace radarplace

namespace radarplace {
namespace {

TEST(ArgParserTest, ParseOrExitCodeTellsACommandWhetherToGoOn) {
  EXPECT_EQ(MakeParser().ParseOrExitCode({"--train", "a", "--out", "x", "--bogus"}), 2);
  EXPECT_EQ(MakeParser().ParseOrExitCode({"--help"}), 0);
  EXPECT_EQ(MakeParser().ParseOrExitCode({"--train", "a", "--out", "x"}), std::nullopt);
}

}  // namespace
}  // namespace radarplace
