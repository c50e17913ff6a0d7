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

// A command's own errors name the program once, whether or not the message came from
// this parser (whose messages already start with it), and carry the exit code.
TEST(ArgParserTest, CommandErrorsNameTheProgramOnceWithTheirExitCode) {
  ArgParser p = MakeParser();
  ASSERT_TRUE(p.Parse({"--train", "a", "--out", "x", "--steps", "many"}).ok());
  const absl::StatusOr<int64_t> steps = p.GetInt("steps");
  ASSERT_FALSE(steps.ok());

  testing::internal::CaptureStderr();
  EXPECT_EQ(p.UsageError(steps.status().message()), 2);
  const std::string usage_error = testing::internal::GetCapturedStderr();
  EXPECT_EQ(usage_error.rfind("radarplace train: --steps expects an integer, got 'many'\n\n", 0), 0u)
      << usage_error;
  EXPECT_NE(usage_error.find("usage: radarplace train"), std::string::npos) << usage_error;

  testing::internal::CaptureStderr();
  EXPECT_EQ(p.Failure(absl::NotFoundError("/data/map: no radar.timestamps")), 1);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "radarplace train: /data/map: no radar.timestamps\n");

  // A message that mentions the program later still gets the prefix.
  testing::internal::CaptureStderr();
  EXPECT_EQ(p.Failure("cannot run radarplace train: twice"), 1);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "radarplace train: cannot run radarplace train: twice\n");
}

}  // namespace
}  // namespace radarplace
