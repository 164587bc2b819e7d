#include "agent/analysis/plots.h"
#include "tests/support/temp_path.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace bootstrap::analysis {
namespace {

namespace fs = std::filesystem;

// The effective world of a default CreateWorld, as summary.json records it.
nlohmann::json DefaultWorld() {
  return {{"width", 300},
          {"height", 200},
          {"wall_thickness", 2},
          {"paddle_width", 4},
          {"paddle_height", 30},
          {"paddle_margin", 10},
          {"paddle_speed", 2},
          {"puck_size", 4},
          {"puck_speed_x", 3},
          {"puck_vy_max", 0.5},
          {"english", 0},
          {"pixel_noise", 0},
          {"random_x_direction", false},
          {"max_steps", 1000}};
}

// One agent whose first episode's band reaches above the cap (12.4, as fig5's did) and whose
// second episode's band reaches below 0.
nlohmann::json Summary(const std::string& experiment) {
  return {{"experiment", experiment},
          {"trials_included", 3},
          {"episodes", 2},
          {"seed", 1},
          {"world_config", DefaultWorld()},
          {"agent_order", {"full"}},
          {"agents",
           {{"full",
             {{"mean_hits", {10.5, 0.2}},
              {"ci95_low", {8.6, -0.3}},
              {"ci95_high", {12.4, 0.7}},
              {"mean_hits_all_episodes", 5.35},
              {"ci95_all_episodes", {-0.5, 11.2}}}}}}};
}

class Plots : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = pong::testing::UniqueTempPath("plots_test");
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The data rows of a plot's .dat file, each split into its fields.
  std::vector<std::vector<std::string>> Rows(const std::string& stem) const {
    std::ifstream in(dir_ / "plots" / (stem + ".dat"));
    std::vector<std::vector<std::string>> rows;
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      std::vector<std::string> row;
      for (std::string f; fields >> f;) row.push_back(f);
      rows.push_back(row);
    }
    return rows;
  }

  std::string Script(const std::string& stem) const {
    std::ifstream in(dir_ / "plots" / (stem + ".gp"));
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }

  fs::path dir_;
};

TEST(MostHitsPerEpisode, ElevenInTheDefaultWorld) {
  // docs/world.md: the first hit 45 steps after the start, then one about every 90 steps, so a
  // 1,000-step episode holds at most 11.
  EXPECT_EQ(MostHitsPerEpisode(DefaultWorld()), 11);
}

TEST(MostHitsPerEpisode, FollowsTheGeometryAndTheCap) {
  nlohmann::json small = DefaultWorld();
  small["width"] = 150;  // 118 px between the faces instead of 268
  EXPECT_EQ(MostHitsPerEpisode(small), 25);
  nlohmann::json fast = DefaultWorld();
  fast["puck_speed_x"] = 6.0;
  EXPECT_EQ(MostHitsPerEpisode(fast), 22);
  nlohmann::json short_cap = DefaultWorld();
  short_cap["max_steps"] = 40;  // over before the puck first reaches a paddle
  EXPECT_EQ(MostHitsPerEpisode(short_cap), 0);
  nlohmann::json partial = DefaultWorld();
  partial.erase("puck_speed_x");
  EXPECT_EQ(MostHitsPerEpisode(partial), std::nullopt);
}

TEST_F(Plots, DrawnBandsStayWithinTheHitsAnEpisodeCanHold) {
  const nlohmann::json summary = Summary("fig5");
  // `true` stands in for gnuplot: the data and script are what is tested, not the PNG.
  ASSERT_TRUE(WritePlots(summary, dir_, "true").ok());
  const auto rows = Rows("fig5");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"1", "10.5", "8.6", "11"}));
  EXPECT_EQ(rows[1], (std::vector<std::string>{"2", "0.2", "0", "0.7"}));
  const std::string script = Script("fig5");
  EXPECT_NE(script.find("most_hits = 11"), std::string::npos);
  EXPECT_NE(script.find("95% CI, clipped to 0-11"), std::string::npos) << script;
}

TEST_F(Plots, BarsAreClippedLikeTheBands) {
  ASSERT_TRUE(WritePlots(Summary("fig6-loi"), dir_, "true").ok());
  const auto rows = Rows("fig6_loi");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"1", "\"full\"", "5.35", "0", "11"}));
  EXPECT_NE(Script("fig6_loi").find("clipped to 0-11"), std::string::npos);
}

TEST_F(Plots, WorldVariantsAreClippedAtZeroOnly) {
  // robustness's arms play worlds of their own: the summary's world bounds none of them.
  ASSERT_TRUE(WritePlots(Summary("robustness"), dir_, "true").ok());
  const auto rows = Rows("robustness_curves");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0][3], "12.4");
  EXPECT_EQ(rows[1][2], "0");
  EXPECT_NE(Script("robustness_curves").find("clipped at 0"), std::string::npos);
}

}  // namespace
}  // namespace bootstrap::analysis
