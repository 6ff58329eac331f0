// The twin behind hal::Hand (issue 5): lifecycle order, statuses for bad input, servo goals
// quantized to encoder counts and judged by the deadband as whole counts, frames of the
// camera's size on the simulated clock.
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/hal/tracker.h"
#include "ijpf/sim/sim_hand.h"

namespace ijpf::sim {
namespace {

SimHandSettings settings(const std::string& object) {
  SimHandSettings s;
  s.hand_urdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";
  s.object_urdf = IJPF_SOURCE_DIR "/urdf/objects/" + object + ".urdf";
  return s;
}

TEST(SimHand, LifecycleReadWriteAndStatuses) {
  SimHand hand(settings("red_hexagon"));
  hal::HandReading reading;
  EXPECT_EQ(hand.read(&reading, nullptr).code, hal::Status::Code::kNotConfigured);
  ASSERT_TRUE(hand.configure().ok());
  EXPECT_EQ(hand.write(Eigen::Vector3d::Zero()).code, hal::Status::Code::kNotActive);
  ASSERT_TRUE(hand.activate().ok());
  hal::CameraFrame frame;
  ASSERT_TRUE(hand.read(&reading, &frame).ok());
  ASSERT_EQ(reading.positions.size(), 3);
  // The loads the servos feel: the grasp closed each finger until its tendon pulled the
  // holding tension (40 N) on the 10.5 mm spool, 0.42 N m; when the object is let go and settles
  // into the pads the tendons relax a little (to 35 N here), and no servo winds past its stop.
  ASSERT_EQ(reading.efforts.size(), 3);
  for (int t = 0; t < 3; ++t) {
    EXPECT_GT(reading.efforts[t], 0.75 * 0.0105 * 40.0) << "actuator " << t;
    EXPECT_LT(reading.efforts[t], 1.02 * 0.0105 * 40.0) << "actuator " << t;
  }
  EXPECT_EQ(frame.image.cols, 640);
  EXPECT_EQ(frame.image.rows, 480);
  const double count = 2 * M_PI / 4096;
  for (int t = 0; t < 3; ++t)  // encoders report whole counts
    EXPECT_NEAR(reading.positions[t] / count, std::round(reading.positions[t] / count), 1e-9);
  // A goal 0.01 rad past the present position: after one control period the servo is there,
  // to the count (0.01 rad is 6.5 counts: the goal rounds to 7).
  const double t0 = reading.stamp;
  Eigen::VectorXd goal = reading.positions;
  goal[1] += 0.01;
  ASSERT_TRUE(hand.write(goal).ok());
  hal::HandReading after;
  ASSERT_TRUE(hand.read(&after, nullptr).ok());
  EXPECT_NEAR(after.positions[1] - reading.positions[1], 7 * count, 1e-9);
  EXPECT_NEAR(after.stamp - t0, 0.12, 1e-9);
  // The tag is in view and tracked to the simulator's POM.
  hal::TrackerSettings ts;
  ts.tag_id = hand.object().tag_id;
  ts.tag_size = hand.object().tag_size;
  const hal::TrackResult r = hal::TagTracker(hand.camera(), ts).track(frame.image);
  EXPECT_TRUE(r.ok()) << r.reason;
  Eigen::Vector3d bad = Eigen::Vector3d::Zero();
  bad[0] = NAN;
  EXPECT_EQ(hand.write(bad).code, hal::Status::Code::kBadInput);
  EXPECT_EQ(hand.write(Eigen::VectorXd::Zero(2)).code, hal::Status::Code::kBadInput);
  EXPECT_TRUE(hand.deactivate().ok());
  EXPECT_EQ(hand.write(goal).code, hal::Status::Code::kNotActive);
}

TEST(SimHand, TheDeadbandIsJudgedOnTheWholeCountsAServoReceives) {
  // A servo is sent whole counts: a goal 1.4 counts past it arrives as 1 count, inside a 1-count
  // deadband, and does not move it; 2.4 counts arrives as 2, outside, and it goes there. The
  // twin server passes goals on in whole counts, so --hal sim must judge them the same way.
  SimHandSettings s = settings("red_hexagon");
  s.deadband_ticks = 1;
  SimHand hand(s);
  ASSERT_TRUE(hand.configure().ok());
  ASSERT_TRUE(hand.activate().ok());
  const double count = 2 * M_PI / 4096;
  hal::HandReading start, after;
  ASSERT_TRUE(hand.read(&start, nullptr).ok());
  Eigen::VectorXd goal = start.positions;
  goal[1] += 1.4 * count;
  ASSERT_TRUE(hand.write(goal).ok());
  ASSERT_TRUE(hand.read(&after, nullptr).ok());
  EXPECT_NEAR(after.positions[1], start.positions[1], 1e-9);
  goal[1] = start.positions[1] + 2.4 * count;
  ASSERT_TRUE(hand.write(goal).ok());
  ASSERT_TRUE(hand.read(&after, nullptr).ok());
  EXPECT_NEAR(after.positions[1] - start.positions[1], 2 * count, 1e-9);
  // Held: the same goal again leaves it where it went.
  ASSERT_TRUE(hand.write(goal).ok());
  ASSERT_TRUE(hand.read(&after, nullptr).ok());
  EXPECT_NEAR(after.positions[1] - start.positions[1], 2 * count, 1e-9);
}

TEST(SimHand, AMissingObjectIsAFailedConfigureNamingTheFile) {
  SimHand hand(settings("no_such_object"));
  const hal::Status s = hand.configure();
  EXPECT_EQ(s.code, hal::Status::Code::kFailed);
  EXPECT_NE(s.message.find("no_such_object.urdf"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace ijpf::sim
