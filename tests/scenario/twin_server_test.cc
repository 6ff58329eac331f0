// The twin server against the Dynamixel backend, in one process (label hil): the backend's
// goals move the twin, its camera stream shows the object moving, and under bus and camera
// faults every position the backend uses is one the twin sent intact; in lockstep, the twin
// moves one control period per goal packet.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <thread>

#include "ijpf/dynamixel/dynamixel_hand.h"
#include "ijpf/hal/tracker.h"
#include "ijpf/scenarios/experiment.h"
#include "ijpf/scenarios/hardware.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/scenarios/twin_server.h"
#include "ijpf/sim/object_model.h"

namespace ijpf::scenarios {
namespace {

namespace fs = std::filesystem;
constexpr double kTwoPi = 2 * M_PI;
constexpr const char* kXm430 = IJPF_SOURCE_DIR "/hal/config/model_o_xm430.yaml";

// The small heart's twin served on a pty and a camera URL (options beyond the defaults from
// `tune`), and the XM430 hardware file pointed at them.
struct ServedTwin {
  ServedTwin(const std::string& name, const std::function<void(TwinServerOptions*)>& tune)
      : dir(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    fs::create_directories(dir);
    sc = load_scenario(IJPF_SOURCE_DIR "/scenarios/heart_small.yaml", {});
    resolve_files(&sc);
    so.hardware = kXm430;
    so.calibration_out = (dir / "palm.yaml").string();
    tune(&so);
    server = std::make_unique<TwinServer>(sc, so);
    serving = std::thread([this] { server->run(stop); });
    HardwareOverrides o;
    o.port = server->servo_port();
    o.camera = server->camera_url();
    o.calibration = so.calibration_out;
    cfg = load_hardware(kXm430, o);
  }
  ~ServedTwin() {
    finish();
    fs::remove_all(dir);
  }
  void finish() {
    stop = true;
    if (serving.joinable()) serving.join();
  }
  std::unique_ptr<hal::TagTracker> tracker(const hal::Hand& hand) const {
    return make_tracker(hand, sim::load_object_model(sc.object), 3, true);
  }

  fs::path dir;
  Scenario sc;
  TwinServerOptions so;
  std::unique_ptr<TwinServer> server;
  std::atomic<bool> stop{false};
  std::thread serving;
  dynamixel::HandConfig cfg;
};

TEST(TwinServer, TheDynamixelBackendMovesTheTwinAndUsesOnlyWhatItSent) {
  ServedTwin twin("ijpf_twin_server", [](TwinServerOptions* so) {
    so->bus_fault_rate = 0.05;   // of ~150 requests: about 7 answers corrupted, dropped or late
    so->frame_fault_rate = 0.1;  // of ~200 frames: about 10 dropped and 10 late
  });
  TwinServer& server = *twin.server;
  const dynamixel::HandConfig& cfg = twin.cfg;
  {
    dynamixel::DynamixelHand hand(cfg, 0.12);
    ASSERT_TRUE(hand.configure().ok());
    // The intrinsics came through the calibration file: the twin's camera.
    EXPECT_EQ(hand.camera().width, 640);
    EXPECT_NEAR(hand.camera().fx, hal::CameraIntrinsics{}.fx, 1e-9);
    ASSERT_TRUE(hand.activate().ok());
    const std::unique_ptr<hal::TagTracker> tracker = twin.tracker(hand);

    // What the backend used is what the servos last sent intact (a corrupted reply is never
    // taken; a late one is drained before the retry).
    int mismatched = 0, reads = 0, tracked = 0;
    auto sense = [&](hal::HandReading* r, std::optional<Eigen::Vector3d>* pom) {
      hal::CameraFrame f;
      const hal::Status st = hand.read(r, &f);
      if (!st.ok()) return st;
      ++reads;
      for (int i = 0; i < 3; ++i) {
        const dynamixel::FingerServo& fs = cfg.fingers[static_cast<std::size_t>(i)];
        const double sent = fs.direction * static_cast<double>(server.servo(fs.id).last_reported - fs.open_count) * kTwoPi / 4096;
        mismatched += r->positions[i] != sent;
      }
      const hal::TrackResult t = tracker->track(f.image);
      pom->reset();
      if (t.ok()) *pom = t.X_CP.translation(), ++tracked;
      return st;
    };
    hal::HandReading home;
    std::optional<Eigen::Vector3d> pom_home;
    ASSERT_TRUE(sense(&home, &pom_home).ok());
    ASSERT_TRUE(pom_home.has_value()) << "the tag is not in the stream's first frame";
    // The grasp is held: the fingers closed (u > 0) on the object.
    for (int i = 0; i < 3; ++i) EXPECT_GT(home.positions[i], 0.1);
    // Exploratory moves as identification makes them: 0.03 rad on one finger, held 0.6 s.
    double moved_max = 0;
    for (int k = 0; k < 6; ++k) {
      Eigen::VectorXd goals = home.positions;
      goals[k % 3] += (k < 3 ? 0.03 : -0.03);
      hal::HandReading r;
      std::optional<Eigen::Vector3d> pom;
      for (int step = 0; step < 5; ++step) {
        ASSERT_TRUE(hand.write(goals).ok());
        ASSERT_TRUE(sense(&r, &pom).ok());
      }
      // The twin's servo went where the bus sent it (a servo stopped a count or two short by
      // the tendon's load is still within the deadband of the twin's servo model).
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.positions[i], goals[i], 3 * kTwoPi / 4096) << "move " << k << " finger " << i;
      if (pom && pom_home) moved_max = std::max(moved_max, (*pom - *pom_home).norm());
    }
    // 0.03 rad of one tendon moves the POM by a millimetre or so (the prior's Jacobians: 0.02
    // to 0.05 rad per mm); the camera shows it.
    EXPECT_GT(moved_max, 0.3e-3);
    EXPECT_LT(moved_max, 5e-3);
    EXPECT_EQ(mismatched, 0);
    EXPECT_GE(tracked, reads - 2);
    const auto counters = hand.counters();
    auto counter = [&](const std::string& name) {
      for (const auto& [n, v] : counters)
        if (n == name) return v;
      ADD_FAILURE() << "no counter " << name;
      return std::nan("");
    };
    // The faults the server made are the ones the backend saw and counted.
    const TwinServerStats st = server.stats();
    EXPECT_GT(st.bus_faulted, 0u);
    EXPECT_GT(counter("bus_failed_attempts"), 0);
    EXPECT_EQ(counter("bus_failed"), 0);  // every one retried
    EXPECT_GT(st.frames_dropped + st.frames_late, 0u);
    EXPECT_GT(counter("camera_frames_received"), counter("camera_frames_used"));
    EXPECT_GT(counter("camera_gaps"), 0);
    EXPECT_GT(counter("camera_frame_age_ms_mean"), 0);
    ASSERT_TRUE(hand.deactivate().ok());
  }
  twin.finish();
  for (const dynamixel::FingerServo& f : cfg.fingers) EXPECT_FALSE(server.servo(f.id).torque);
}

TEST(TwinServer, InLockstepTheTwinMovesOneControlPeriodPerGoalPacket) {
  // The diagnostic mode: physics stands still until a goal packet comes, then advances exactly
  // the client's control period. However long the client takes, simulated time is the number
  // of packets times the period, and the camera shows where the twin stopped.
  ServedTwin twin("ijpf_twin_lockstep", [](TwinServerOptions* so) { so->lockstep_s = 0.12; });
  const dynamixel::HandConfig& cfg = twin.cfg;
  int packets = 0;
  double moved = 0, still = 0;
  {
    dynamixel::DynamixelHand hand(cfg, 0.12);
    ASSERT_TRUE(hand.configure().ok());
    ASSERT_TRUE(hand.activate().ok());
    const std::unique_ptr<hal::TagTracker> tracker = twin.tracker(hand);
    auto sense = [&](hal::HandReading* r) -> std::optional<Eigen::Vector3d> {
      hal::CameraFrame f;
      if (!hand.read(r, &f).ok()) return std::nullopt;
      const hal::TrackResult t = tracker->track(f.image);
      if (!t.ok()) return std::nullopt;
      return t.X_CP.translation();
    };
    hal::HandReading home;
    const std::optional<Eigen::Vector3d> p0 = sense(&home);
    ASSERT_TRUE(p0.has_value());
    // A wait with no packet: the twin stands still.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    hal::HandReading r;
    const std::optional<Eigen::Vector3d> p1 = sense(&r);
    ASSERT_TRUE(p1.has_value());
    still = (*p1 - *p0).norm();
    // Two moves, each written three times (a hold: three packets).
    for (int k = 0; k < 2; ++k) {
      Eigen::VectorXd goals = home.positions;
      goals[k] += 0.03;
      for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(hand.write(goals).ok());
        ++packets;
        const std::optional<Eigen::Vector3d> p = sense(&r);
        ASSERT_TRUE(p.has_value());
        moved = std::max(moved, (*p - *p0).norm());
      }
    }
    ASSERT_TRUE(hand.deactivate().ok());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  twin.finish();
  const TwinServerStats st = twin.server->stats();
  EXPECT_EQ(twin.server->servo(cfg.fingers.front().id).goal_writes, static_cast<std::uint64_t>(packets));
  EXPECT_NEAR(st.sim_time_s, packets * 0.12, 2e-3);  // a physics step either way
  EXPECT_GT(st.wall_time_s, st.sim_time_s + 0.5);   // the client's own pace, and the waits
  // Standing still, two frames differ by tracker noise only (about 0.005 mm); a 0.03 rad move
  // of one tendon carries the POM a millimetre or so.
  EXPECT_LT(still, 0.03e-3);
  EXPECT_GT(moved, 0.3e-3);
}

}  // namespace
}  // namespace ijpf::scenarios
