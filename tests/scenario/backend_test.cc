// Trials that differ (issue 13), on the twin (label sim): two seeds of one row start from
// different grasps, while with the variation off they start from the same one (the draw itself:
// grasp_draw_test.cc).
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/scenarios/backend.h"
#include "ijpf/sim/sim_hand.h"

namespace ijpf::scenarios {
namespace {

const std::string kRow = IJPF_SOURCE_DIR "/scenarios/icra_c.yaml";

struct Start {
  Eigen::Vector3d pom;      // m, the POM in the camera frame after the grasp settled
  Eigen::VectorXd goals;    // rad, the servo goals the grasp closed to
};

Start grasp(std::uint64_t seed, bool vary) {
  Scenario s = load_scenario(kRow, {std::string("realism.vary_grasp=") + (vary ? "true" : "false")});
  s.seed = seed;
  Backend b = make_backend(s, {});
  auto* twin = dynamic_cast<sim::SimHand*>(b.hand.get());
  EXPECT_NE(twin, nullptr);
  const hal::Status st = b.hand->configure();
  EXPECT_TRUE(st.ok()) << st.message;
  return {twin->true_pom_in_camera().translation(), twin->grasp_goals()};
}

TEST(TwinTrials, TwoSeedsOfOneRowStartFromDifferentGrasps) {
  const Start a = grasp(11, true), b = grasp(12, true);
  // Placements drawn up to 1.5 mm apart per axis: the POMs start apart by a good fraction of that,
  // and the fingers closed to other servo angles: at least one encoder count apart (the grasp
  // closes in whole counts). By how many counts depends on the last bits of the physics: 2, 3
  // or 4 counts (3.1, 4.6 and 6.1 mrad) with gravity scaled by 1 + 2e-13, 1 + 3e-13 and 1, so a
  // bound of 5 mrad passed or failed with the rounding.
  std::printf("seed 11 POM %.3f %.3f %.3f mm, seed 12 %.3f %.3f %.3f mm\n", 1e3 * a.pom.x(), 1e3 * a.pom.y(),
              1e3 * a.pom.z(), 1e3 * b.pom.x(), 1e3 * b.pom.y(), 1e3 * b.pom.z());
  EXPECT_GT((a.pom - b.pom).norm(), 0.2e-3);
  const double count = 2 * M_PI / load_scenario(kRow, {}).servo_ticks_per_rev;  // rad
  EXPECT_GT((a.goals - b.goals).cwiseAbs().maxCoeff(), 0.5 * count);
  // With the variation off, a seed changes nothing about the grasp.
  const Start c = grasp(11, false), d = grasp(12, false);
  EXPECT_EQ(c.pom, d.pom);
  EXPECT_EQ(c.goals, d.goals);
}

}  // namespace
}  // namespace ijpf::scenarios
