// Trials that differ (issue 13): the seed draws the twin's grasp within the scenario's
// realism.* ranges: the draw itself, its ranges, determinism and switches (unit; on the twin:
// backend_test.cc).
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/scenarios/backend.h"

namespace ijpf::scenarios {
namespace {

const std::string kRow = IJPF_SOURCE_DIR "/scenarios/icra_c.yaml";

TEST(GraspDraw, WithinTheRangesDifferentPerSeedAndOffWhenSwitchedOff) {
  Scenario s = load_scenario(kRow);
  double max_x = 0, max_yaw = 0, max_f = 0, max_m = 0, max_o = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    s.seed = seed;
    const GraspDraw d = draw_grasp(s);
    EXPECT_TRUE(d.varied);
    max_x = std::max(max_x, d.placement.cwiseAbs().maxCoeff());
    max_yaw = std::max(max_yaw, std::abs(d.yaw));
    max_f = std::max(max_f, std::abs(d.friction_scale - 1));
    max_m = std::max(max_m, std::abs(d.mass_scale - 1));
    for (double o : d.servo_offset_counts) max_o = std::max(max_o, std::abs(o));
  }
  // The defaults: +-1.5 mm, +-5 degrees, +-10% friction and mass, +-2 counts; 200 uniform draws
  // come within 5% of each bound.
  EXPECT_LE(max_x, 1.5e-3);
  EXPECT_GT(max_x, 0.95 * 1.5e-3);
  EXPECT_LE(max_yaw, 5 * M_PI / 180);
  EXPECT_GT(max_yaw, 0.95 * 5 * M_PI / 180);
  EXPECT_LE(max_f, 0.1);
  EXPECT_GT(max_f, 0.095);
  EXPECT_LE(max_m, 0.1);
  EXPECT_GT(max_m, 0.095);
  EXPECT_LE(max_o, 2.0);
  EXPECT_GT(max_o, 1.9);
  // The same seed, the same draw; another seed, another.
  s.seed = 7;
  const GraspDraw a = draw_grasp(s), b = draw_grasp(s);
  EXPECT_EQ(a.placement, b.placement);
  EXPECT_EQ(a.servo_offset_counts, b.servo_offset_counts);
  s.seed = 8;
  EXPECT_NE(draw_grasp(s).placement, a.placement);
  // One range off leaves the others' draws as they were.
  s.seed = 7;
  s.yaw_deg = 0;
  const GraspDraw no_yaw = draw_grasp(s);
  EXPECT_EQ(no_yaw.yaw, 0.0);
  EXPECT_EQ(no_yaw.placement, a.placement);
  EXPECT_EQ(no_yaw.friction_scale, a.friction_scale);
  // All off.
  s.vary_grasp = false;
  const GraspDraw off = draw_grasp(s);
  EXPECT_FALSE(off.varied);
  EXPECT_EQ(off.placement, Eigen::Vector2d::Zero());
  EXPECT_EQ(off.friction_scale, 1.0);
  EXPECT_EQ(off.mass_scale, 1.0);
  EXPECT_EQ(off.servo_offset_counts, std::vector<double>(3, 0.0));
  // The scenario keys.
  const Scenario set = load_scenario(kRow, {"realism.vary_grasp=false", "realism.placement_mm=0.5"});
  EXPECT_FALSE(set.vary_grasp);
  EXPECT_EQ(set.placement_mm, 0.5);
  EXPECT_THROW(load_scenario(kRow, {"realism.vary_grasp=maybe"}), ScenarioError);
}

}  // namespace
}  // namespace ijpf::scenarios
