// The experiment loop's stages against a scripted hand (tests/scenario/fake_hand.h; no Bullet,
// no rendering): exploration draws and their bounds, settling, held-out moves, tag loss during
// identification and during the path, the abort on a slipped object, and the recorders'
// outputs. The hand is linear with a known J, so what the stages should do is known.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/LU>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fake_hand.h"
#include "ijpf/filter/linear_posterior.h"
#include "ijpf/filter/online.h"
#include "ijpf/filter/rng.h"
#include "ijpf/hal/profile.h"
#include "ijpf/scenarios/loop.h"
#include "ijpf/scenarios/recorders.h"

namespace ijpf::scenarios {
namespace {

using testing::FakeHand;
using testing::FakeTracker;

// A broad prior around nothing in particular: every entry N(0, 3 x the largest true entry).
filter::Prior broad_prior(const Eigen::Matrix3d& jinv) {
  filter::Prior p;
  p.mean = Eigen::MatrixXd::Zero(3, 3);
  p.std = Eigen::MatrixXd::Constant(3, 3, 3 * jinv.cwiseAbs().maxCoeff());
  p.actuators = {"thumb", "right", "left"};
  return p;
}

struct Rig {
  FakeHand hand;
  FakeTracker tracker{hand};
  HandLoop loop{hand, tracker};
  filter::LinearPosterior est;
  filter::Rng rng{5, 1};
  Rig() : est(broad_prior(Eigen::Matrix3d(FakeHand().J.inverse())), 0.003) { hand.activate(); }
};

// Records what the stages tell.
struct Log : Observer {
  std::vector<ExploreRecord> moves;
  std::vector<int> steps_applied, steps_waiting;
  int samples = 0, identified = 0, path_ends = 0;
  void on_sample(const Sample&) override { ++samples; }
  void on_explore(const ExploreRecord& r) override { moves.push_back(r); }
  void on_identified(const Identification&) override { ++identified; }
  void on_step(const StepRecord& r) override {
    if (r.applied) steps_applied.push_back(r.step);
    if (r.follow->status == control::FollowStatus::kWaiting) steps_waiting.push_back(r.step);
  }
  void on_path_end(const FollowResult&) override { ++path_ends; }
};

TEST(Identify, ExplorationStaysInBoundsSettlesAndIdentifiesTheHand) {
  Rig rig;
  Log log;
  rig.loop.add_observer(&log);
  IdentifySettings s;
  s.explore_rad = 0.03;
  s.min_move_ratio = 1.4;
  s.settle_periods = 2;
  s.held_out = 3;
  const Identification id = identify(rig.loop, rig.est, rig.rng, s);
  ASSERT_TRUE(id.outcome.ok()) << id.outcome.message;
  EXPECT_TRUE(id.converged);
  EXPECT_EQ(log.identified, 1);
  EXPECT_TRUE(id.home.isApprox(rig.hand.u0));
  // Every goal within +-explore_rad of where identification began; each move at least
  // min_move_ratio * explore_rad long (from the goals before it).
  Eigen::Vector3d previous = rig.hand.u0;
  for (const ExploreRecord& m : log.moves) {
    EXPECT_LE((m.goals - rig.hand.u0).cwiseAbs().maxCoeff(), s.explore_rad) << "move " << m.index;
    EXPECT_GE((m.goals - previous).norm(), s.min_move_ratio * s.explore_rad) << "move " << m.index;
    previous = m.goals;
  }
  // MOVEHAND then settling: settle_periods + 1 writes of the same goal before each sample.
  ASSERT_EQ(rig.hand.writes_before_read.size(), log.moves.size() + 1);
  for (std::size_t k = 1; k < rig.hand.writes_before_read.size(); ++k)
    EXPECT_EQ(rig.hand.writes_before_read[k] - rig.hand.writes_before_read[k - 1], s.settle_periods + 1);
  // The moves given to the estimator and those held out: the estimator saw only the first.
  EXPECT_EQ(static_cast<int>(id.used.size()), id.iterations);
  ASSERT_EQ(id.held.size(), 3u);
  EXPECT_EQ(log.moves.size(), id.used.size() + id.held.size());
  for (std::size_t k = 0; k < log.moves.size(); ++k) EXPECT_EQ(log.moves[k].held_out, k >= id.used.size());
  // The moves are the encoders' moves and the POM's changes: u = J^-1 chi exactly, so the estimate
  // is J^-1 and predicts the held-out moves.
  for (const filter::Move& m : id.used) EXPECT_TRUE((rig.hand.J * m.u).isApprox(m.chi_delta, 1e-12));
  const Eigen::Matrix3d jinv = rig.hand.J.inverse();
  EXPECT_LT((id.jinv - jinv).norm() / jinv.norm(), 0.02);
  EXPECT_LT(id.held_out_error, 0.02);
}

TEST(Identify, MovesWithTheTagLostAreDrawnAgainAndTooManyStopIt) {
  Rig rig;
  Log log;
  rig.loop.add_observer(&log);
  // Lost on the third sample (read 2): the move ending there (move 2) and the one starting from it
  // (move 3) have no POM change and are drawn again.
  rig.hand.lost_reads = {2};
  IdentifySettings s;
  s.held_out = 0;
  const Identification id = identify(rig.loop, rig.est, rig.rng, s);
  ASSERT_TRUE(id.outcome.ok()) << id.outcome.message;
  EXPECT_EQ(id.lost_moves, 2);
  ASSERT_GE(log.moves.size(), 3u);
  EXPECT_TRUE(log.moves[0].move.has_value());
  EXPECT_FALSE(log.moves[1].move.has_value());
  EXPECT_FALSE(log.moves[2].move.has_value());
  EXPECT_TRUE(id.converged);
  EXPECT_EQ(static_cast<int>(log.moves.size()), id.iterations + 2);

  // The tag never comes back after the first sample: more than max_lost_moves lost moves.
  Rig lost;
  lost.hand.lost_if = [](int read) { return read >= 1; };
  s.max_lost_moves = 5;
  const Identification none = identify(lost.loop, lost.est, lost.rng, s);
  EXPECT_EQ(none.outcome.status, StageStatus::kTagLost);
  EXPECT_NE(none.outcome.message.find("lost on more than 5 moves"), std::string::npos) << none.outcome.message;
  EXPECT_EQ(none.lost_moves, 6);
  EXPECT_EQ(none.iterations, 0);
}

// An estimator that can use no move (a prior no move can inform: every weight underflows):
// identification still ends after max_iterations moves, unconverged, each move counted as
// rejected. It used to wait for the estimator's own count, which never moved: "move 0" forever.
class UselessEstimator : public filter::Estimator {
 public:
  UselessEstimator() : Estimator(3, 3, {}), jinv_(Eigen::MatrixXd::Zero(3, 3)) {}
  const Eigen::MatrixXd& estimate() const override { return jinv_; }
  Eigen::MatrixXd spread() const override { return Eigen::MatrixXd::Ones(3, 3); }
  std::string name() const override { return "useless"; }

 private:
  filter::Status do_update(const Eigen::VectorXd&, const Eigen::VectorXd&, filter::StepReport*) override {
    return filter::Status::kDegenerate;
  }
  Eigen::MatrixXd jinv_;
};

TEST(Identify, AnEstimatorThatUsesNoMoveStillStopsAtMaxIterations) {
  FakeHand hand;
  hand.activate();
  FakeTracker tracker(hand);
  HandLoop loop(hand, tracker);
  UselessEstimator est;
  filter::Rng rng(1, 2);
  IdentifySettings s;
  s.max_iterations = 7;
  s.held_out = 0;
  const Identification id = identify(loop, est, rng, s);
  EXPECT_TRUE(id.outcome.ok());
  EXPECT_FALSE(id.converged);
  EXPECT_EQ(id.iterations, 0);
  EXPECT_EQ(id.rejected_moves, 7);
  EXPECT_EQ(hand.reads, 8);  // the first sample and one per move
}

// A square of 2 mm sides, its corners the defining points, waypoints every 0.5 mm.
Shape square() {
  Shape shape;
  const double mm = 1e-3;
  shape.waypoints = control::resample({{0, 0, 0}, {2 * mm, 0, 0}, {2 * mm, 2 * mm, 0}, {0, 2 * mm, 0}, {0, 0, 0}},
                                      0.5 * mm, &shape.defining);
  return shape;
}

FollowSettings follow_settings_for_tests() {
  FollowSettings s;
  s.follower.tolerance = 0.3e-3;
  s.follower.max_actuator_step = 1.0;  // no step limit: each step lands on its goal
  s.follower.max_lost_steps = 4;
  s.spacing = 0.5e-3;
  s.centre = true;
  return s;
}
// Issue 15: `ijpf bench run`'s parts are timed where the loop does them: one track per sample,
// one estimator update per move given, every observer call under the recorders; and nothing is
// counted while the profile is off.
TEST(Profile, TimesTheLoopsPartsWhereTheyAreDone) {
  namespace profile = hal::profile;
  using P = profile::Part;
  {
    Rig off;
    profile::reset();
    (void)identify(off.loop, off.est, off.rng, IdentifySettings{});
    const profile::Totals none = profile::totals();
    for (int k = 0; k < static_cast<int>(P::kCount); ++k) EXPECT_EQ(none.calls[k], 0);
  }
  Rig rig;
  Log log;
  rig.loop.add_observer(&log);
  profile::reset();
  profile::enable(true);
  const Identification id = identify(rig.loop, rig.est, rig.rng, IdentifySettings{});
  profile::enable(false);
  ASSERT_TRUE(id.outcome.ok()) << id.outcome.message;
  const profile::Totals t = profile::totals();
  EXPECT_EQ(t.count(P::kTrack), log.samples);
  EXPECT_EQ(t.count(P::kEstimator), id.iterations);
  // on_sample per sample, on_explore per move, on_identified once.
  EXPECT_EQ(t.count(P::kRecorders), log.samples + static_cast<long>(log.moves.size()) + 1);
  EXPECT_EQ(t.count(P::kPhysics), 0);  // a scripted hand: no twin
  for (P p : {P::kTrack, P::kEstimator, P::kRecorders}) EXPECT_GT(t[p], 0.0) << profile::name(p);
  EXPECT_NEAR(id.filter_seconds, t[P::kEstimator], 0.01);
  const profile::Totals zero = t - t;
  EXPECT_EQ(zero.count(P::kTrack), 0);
}

// Windowed reads (issue 15): the loop asks the camera for the tracker's window, tracks the
// window where the camera read one, and reads the whole image again (the same instant on the
// twin) where the tag has left it; off, and on a camera that reads whole images only, nothing
// changes. The samples say which frames were windows and which missed.
TEST(Loop, WindowedReadsAskForTheTrackersWindowAndReadWholeWhereItMisses) {
  struct Counts : Observer {
    int samples = 0, windowed = 0, missed = 0, with_pom = 0;
    void on_sample(const Sample& s) override {
      ++samples, windowed += s.windowed, missed += s.window_missed, with_pom += s.pom.has_value();
    }
  };
  for (int mode = 0; mode < 3; ++mode) {  // 0: off; 1: on, a whole-image camera; 2: on, a windowing one
    Rig rig;
    Counts c;
    rig.loop.add_observer(&c);
    rig.loop.set_windowed_reads(mode > 0);
    rig.hand.reads_windows = mode == 2;
    rig.hand.window_misses = {4, 10};  // reads: sense 4's first, sense 9's first
    for (int k = 0; k < 10; ++k) ASSERT_TRUE(rig.loop.sense().ok());
    EXPECT_EQ(c.samples, 10);
    EXPECT_EQ(c.with_pom, 10) << "mode " << mode;  // a miss costs a read, not the sample
    if (mode < 2) {
      EXPECT_EQ(rig.hand.reads, 10);
      EXPECT_EQ(c.windowed, 0);
      EXPECT_EQ(rig.tracker.windows_tracked, 0);
      for (const cv::Rect& r : rig.hand.frame_regions) EXPECT_TRUE(r.empty());
      continue;
    }
    // Every read a window, but the second of each miss, which is whole.
    EXPECT_EQ(c.windowed, 10);
    EXPECT_EQ(c.missed, 2);
    ASSERT_EQ(rig.hand.reads, 12);
    EXPECT_EQ(rig.tracker.windows_tracked, 10);
    for (int read = 0; read < 12; ++read)
      EXPECT_EQ(rig.hand.frame_regions[read].empty(), read == 5 || read == 11) << "read " << read;
    EXPECT_EQ(rig.loop.now().frame.region, cv::Rect()) << "the last sample was a miss: its frame is the whole one";
    EXPECT_TRUE(rig.loop.now().window_missed);
  }
}

TEST(Follow, TheExactInverseDrawsTheSquareAndAShortTagLossIsWaitedOut) {
  Rig rig;
  Log log;
  rig.loop.add_observer(&log);
  rig.hand.lost_if = [](int read) { return read >= 6 && read < 9; };  // three samples mid-path
  const Shape shape = square();
  const FollowResult r = follow(rig.loop, rig.hand.J.inverse(), shape, rig.hand.u0, follow_settings_for_tests());
  ASSERT_TRUE(r.outcome.ok()) << r.outcome.message;
  EXPECT_TRUE(r.stopped.empty());
  ASSERT_EQ(r.results.size(), shape.waypoints.size());
  for (const auto& w : r.results) EXPECT_TRUE(w.reached) << w.index;
  EXPECT_EQ(log.steps_waiting.size(), 3u);
  EXPECT_EQ(log.path_ends, 1);
  // The POM ends at the square's last corner: the start (the square centred on it) plus the
  // offset of its first point from its centre.
  const Eigen::Vector3d start = rig.hand.chi0, centre(1e-3, 1e-3, 0);
  EXPECT_LT((rig.hand.pom() - (start - centre)).norm(), 0.3e-3);
  // Goals stayed within range of home.
  for (const auto& w : rig.hand.writes) EXPECT_LE((w - rig.hand.u0).cwiseAbs().maxCoeff(), 0.6 + 1e-12);
}

TEST(Follow, ATagLostForTooLongStopsThePath) {
  Rig rig;
  rig.hand.lost_if = [](int read) { return read >= 5; };
  const FollowResult r = follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, follow_settings_for_tests());
  EXPECT_EQ(r.outcome.status, StageStatus::kTagLost);
  EXPECT_NE(r.stopped.find("the tag stayed lost for 4 steps (scripted loss)"), std::string::npos) << r.stopped;
  // No goal changed while the tag was lost.
  const int before_loss = rig.hand.writes_before_read[5];
  for (std::size_t k = before_loss; k < rig.hand.writes.size(); ++k) EXPECT_EQ(rig.hand.writes[k], rig.hand.writes[before_loss - 1]);
}

TEST(Follow, AnObjectThatSlipsAbortsThePath) {
  Rig rig;
  rig.hand.slip = Eigen::Vector3d(0, 0, 0.006);  // 6 mm toward the palm, past the 5 mm abort distance
  rig.hand.slip_at_read = 6;
  const FollowResult r = follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, follow_settings_for_tests());
  EXPECT_EQ(r.outcome.status, StageStatus::kSlipped);
  EXPECT_NE(r.stopped.find("mm from the goal path: the object slipped or fell"), std::string::npos) << r.stopped;
  EXPECT_EQ(r.steps, 6);  // steps 0 to 5 applied; step 6 saw the slip (sample 6)
  EXPECT_LT(r.results.size(), square().waypoints.size());
}

TEST(Follow, TheTagOutOfViewAtTheStartIsAnOutcome) {
  Rig rig;
  rig.hand.lost_reads = {0};
  const FollowResult r = follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, follow_settings_for_tests());
  EXPECT_EQ(r.outcome.status, StageStatus::kTagLost);
  EXPECT_NE(r.outcome.message.find("not in view at the start"), std::string::npos);
}

// The grip guard (control.grip_floor_nm): with a slack tendon reported, the follower's steps
// are shaped by it; with no loads reported at all, the path stops as a hand error, torque still
// the caller's to turn off, rather than the follower throwing mid-path.
TEST(Follow, TheGripGuardShapesStepsAndNeedsTheLoads) {
  struct Grips : Observer {
    int shaped = 0;
    void on_step(const StepRecord& r) override { shaped += r.follow->grip; }
  };
  // One finger's load at `odd` for samples 3 to 5 (the linear hand does not change it by
  // itself), the others at 0.5 N m: how many steps the guard shaped.
  auto shaped = [](const FollowSettings& s, const Eigen::Vector3d& odd) {
    Rig rig;
    rig.hand.efforts_at = [odd](int read) {
      return read >= 3 && read < 6 ? Eigen::VectorXd(odd) : Eigen::VectorXd(Eigen::Vector3d::Constant(0.5));
    };
    Grips grips;
    rig.loop.add_observer(&grips);
    const FollowResult r = follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, s);
    EXPECT_TRUE(r.outcome.ok()) << r.outcome.message;
    return grips.shaped;
  };
  // With no loads reported at all.
  auto blind = [](const FollowSettings& s) {
    Rig rig;
    rig.hand.efforts.resize(0);
    return follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, s);
  };
  FollowSettings floor = follow_settings_for_tests();
  floor.follower.grip_floor = 0.2;
  EXPECT_EQ(shaped(floor, Eigen::Vector3d(0.5, 0.1, 0.5)), 3);  // the right finger's tendon slack
  const FollowResult b = blind(floor);
  EXPECT_EQ(b.outcome.status, StageStatus::kHandError);
  EXPECT_NE(b.stopped.find("the grip guard needs 3 finite actuator loads; the fake hand reported 0"), std::string::npos) << b.stopped;
  // The ceiling alone (control.grip_ceiling_nm) shapes the steps where a load is over it, and
  // needs the loads just as the floor does.
  FollowSettings ceiling = follow_settings_for_tests();
  ceiling.follower.grip_ceiling = 0.8;
  EXPECT_EQ(shaped(ceiling, Eigen::Vector3d(0.5, 0.9, 0.5)), 3);
  EXPECT_EQ(blind(ceiling).outcome.status, StageStatus::kHandError);
}

// The recorders after identification and the square with the exact inverse: every file there,
// path.csv one line per step, metrics.json's figures as the linear hand makes them (each step
// lands on its goal: the step-result reading is 0, the lag reading at least the tolerance).
// Issue 19: the grasp changes part way along the path (the POM now moves three times as far
// along x per actuator rad). A fixed J^+ then overshoots x by 200% each step, which diverges
// (|1 - 3| > 1); an online estimator given every control step learns the new J and finishes.
struct GraspChange : Observer {
  FakeHand& hand;
  int at_step;
  double factor;
  GraspChange(FakeHand& h, int step, double x_factor = 3.0) : hand(h), at_step(step), factor(x_factor) {}
  void on_step(const StepRecord& r) override {
    if (r.step != at_step) return;
    hand.chi0 = hand.pom();  // continuous at the change
    hand.u0 = hand.u;
    hand.J.row(0) *= factor;
  }
};

TEST(Follow, AnOnlineEstimatorFollowsAGraspThatChangesAFixedJinvDoesNot) {
  FollowSettings s = follow_settings_for_tests();
  s.follower.max_actuator_step = 0.02;  // rad: the shipped step limit
  s.follower.max_steps_per_waypoint = 20;
  s.follower.tolerance = 0.1e-3;
  s.online_min_move = 1e-6;
  int reached[2] = {0, 0};
  for (int use_online = 0; use_online < 2; ++use_online) {
    Rig rig;
    GraspChange change(rig.hand, 5);
    rig.loop.add_observer(&change);
    const Eigen::Matrix3d jinv = rig.hand.J.inverse();
    filter::Prior belief;  // identification's: the old J^+, fairly sure of it
    belief.mean = jinv;
    belief.std = Eigen::MatrixXd::Constant(3, 3, 0.05 * jinv.cwiseAbs().maxCoeff());
    filter::KalmanSettings k;
    k.sigma = 0.003;
    k.forgetting = 0.8;
    filter::KalmanJacobian rls(belief, k);
    const FollowResult r = follow(rig.loop, jinv, square(), rig.hand.u0, s, use_online ? &rls : nullptr);
    for (const auto& w : r.results) reached[use_online] += w.reached;
    if (use_online) {
      EXPECT_TRUE(r.outcome.ok()) << r.outcome.message;
      EXPECT_EQ(r.online, rls.name());
      EXPECT_GT(r.online_updates, 10);
      EXPECT_EQ(r.online_rejected, 0);
      // It learnt the new x row of J^+'s inverse: J^+ J is the identity again.
      EXPECT_LT((rls.estimate() * rig.hand.J - Eigen::Matrix3d::Identity()).norm(), 0.1);
    } else {
      EXPECT_TRUE(r.online.empty());
    }
  }
  EXPECT_EQ(reached[1], static_cast<int>(square().waypoints.size()));
  EXPECT_LT(reached[0], reached[1]);
}

// The square with the shipped step limit, every step given to the trigger, a short window.
FollowSettings trigger_settings_for_tests(double threshold) {
  FollowSettings s = follow_settings_for_tests();
  s.follower.max_actuator_step = 0.02;
  s.follower.max_steps_per_waypoint = 20;
  s.follower.tolerance = 0.1e-3;
  s.online_min_move = 1e-6;
  s.trigger.window = 4;
  s.trigger.threshold = threshold;
  return s;
}

// Issue 19: the same change with J^+ fixed and the trigger on: its window of prediction errors
// fills with the new steps, it fires, Algorithm 1 runs again from the J^+ in use, and the path
// finishes with the new J^+; the same path without the change never fires (the fake hand has no
// noise: a right J^+ predicts every step exactly).
TEST(Follow, TheTriggerReidentifiesWhenTheGraspChangesAndOnlyThen) {
  const FollowSettings s = trigger_settings_for_tests(0.3);
  for (const bool change : {false, true}) {
    Rig rig;
    GraspChange grasp(rig.hand, change ? 5 : 1 << 30);
    Log log;
    rig.loop.add_observer(&grasp);
    rig.loop.add_observer(&log);
    const Eigen::Matrix3d jinv = rig.hand.J.inverse();
    Reidentify reid;
    reid.identify.held_out = 3;  // ignored: re-identification holds none back
    reid.prior_std = Eigen::MatrixXd::Constant(3, 3, 3 * jinv.cwiseAbs().maxCoeff());
    reid.rng = &rig.rng;
    reid.max = 2;
    const FollowResult r = follow(rig.loop, jinv, square(), rig.hand.u0, s, nullptr, &reid);
    EXPECT_TRUE(r.outcome.ok()) << r.outcome.message;
    EXPECT_TRUE(r.reidentify);
    int reached = 0;
    for (const auto& w : r.results) reached += w.reached;
    EXPECT_EQ(reached, static_cast<int>(square().waypoints.size())) << (change ? "changed" : "unchanged");
    if (!change) {
      EXPECT_TRUE(r.reidentifications.empty());
      EXPECT_EQ(log.identified, 0);
      continue;
    }
    ASSERT_EQ(r.reidentifications.size(), 1u);
    const Reidentified& e = r.reidentifications[0];
    EXPECT_GT(e.step, 5);
    EXPECT_LE(e.step, 5 + 2 * s.trigger.window);  // the window's steps after the change, and a few left out
    EXPECT_GT(e.prediction_error, s.trigger.threshold);
    EXPECT_TRUE(e.converged);
    EXPECT_GE(e.moves, 3);
    // The x row of J tripled: J^+'s x column shrinks to a third, a change of about 0.5 of J^+.
    EXPECT_GT(e.jinv_change, 0.2);
    // It predicts the window's steps better than the J^+ in use, so it steers.
    EXPECT_LT(e.error_new, e.error_in_use);
    EXPECT_TRUE(e.adopted);
    // Its moves were told as re-identification 1, with no moves held out, and it was announced.
    EXPECT_EQ(log.identified, 1);
    ASSERT_GE(static_cast<int>(log.moves.size()), e.moves);
    for (const ExploreRecord& m : log.moves) {
      EXPECT_EQ(m.reidentification, 1);
      EXPECT_FALSE(m.held_out);
    }
  }
}

// A re-identification whose exploration loses the tag gives up after max_lost_moves, goes back
// to where the path was and resumes with the J^+ in use: the path is not lost with it. Here the
// grasp changes by half along x (a fixed J^+ then overshoots by 50% a step, which still
// converges) and the tag is out of view from the second exploratory move until the path resumes.
struct TagLostWhileExploring : Observer {
  bool exploring = false;
  void on_explore(const ExploreRecord& r) override { exploring = r.reidentification > 0; }
  void on_step(const StepRecord&) override { exploring = false; }
};

TEST(Follow, AReidentificationThatLosesTheTagResumesThePathWithTheJinvItHad) {
  const FollowSettings s = trigger_settings_for_tests(0.05);
  Rig rig;
  GraspChange grasp(rig.hand, 5, 1.5);
  TagLostWhileExploring lose;
  rig.loop.add_observer(&grasp);
  rig.loop.add_observer(&lose);
  rig.hand.lost_if = [&](int) { return lose.exploring; };
  const Eigen::Matrix3d jinv = rig.hand.J.inverse();
  Reidentify reid;
  reid.prior_std = Eigen::MatrixXd::Constant(3, 3, 3 * jinv.cwiseAbs().maxCoeff());
  reid.rng = &rig.rng;
  reid.max = 2;
  reid.max_lost_moves = 3;
  const FollowResult r = follow(rig.loop, jinv, square(), rig.hand.u0, s, nullptr, &reid);
  EXPECT_TRUE(r.outcome.ok()) << r.outcome.message;
  int reached = 0;
  for (const auto& w : r.results) reached += w.reached;
  EXPECT_EQ(reached, static_cast<int>(square().waypoints.size()));
  ASSERT_EQ(r.reidentifications.size(), 2u);  // it fired again: the J^+ was still the old one
  for (const Reidentified& e : r.reidentifications) {
    EXPECT_TRUE(e.tag_lost);
    EXPECT_FALSE(e.converged);
    EXPECT_FALSE(e.adopted);
    EXPECT_TRUE(std::isnan(e.error_new));
    EXPECT_EQ(e.jinv_change, 0.0);
  }
}

// Exploration and the path's steps can see different Jacobians (on the twin, perhaps the pads'
// friction making the grasp's response depend on the direction of motion). Here the path's x row
// grows by half at step 5, which fires the trigger, while exploration sees that row at a tenth of
// the path's: the re-identified J^+ moves towards exploration's and predicts the window's steps
// worse than the J^+ in use, so it is not adopted and the path goes on with the J^+ in use (the
// trigger fires again; that re-identification does not converge). With only_if_better off the
// same J^+ is adopted.
struct ExplorationSeesAnotherJacobian : Observer {
  FakeHand& hand;
  Eigen::Matrix3d path_J, explore_J;
  bool exploring = false;
  explicit ExplorationSeesAnotherJacobian(FakeHand& h) : hand(h) {}
  void on_explore(const ExploreRecord& r) override {
    if (r.reidentification == 0 || exploring) return;
    exploring = true;
    path_J = hand.J;
    explore_J = hand.J;
    explore_J.row(0) /= 10;  // the path's x row, seen at a tenth
    hand.chi0 = hand.pom();
    hand.u0 = hand.u;
    hand.J = explore_J;
  }
  void on_step(const StepRecord&) override {
    if (!exploring) return;
    exploring = false;
    hand.chi0 = hand.pom();
    hand.u0 = hand.u;
    hand.J = path_J;
  }
};

TEST(Follow, AReidentifiedJinvThatPredictsThePathWorseIsNotAdopted) {
  const FollowSettings s = trigger_settings_for_tests(0.05);
  for (const bool only_if_better : {true, false}) {
    Rig rig;
    GraspChange grasp(rig.hand, 5, 1.5);  // a fixed J^+ overshoots x by 50% a step: it still converges
    ExplorationSeesAnotherJacobian other(rig.hand);
    rig.loop.add_observer(&grasp);
    rig.loop.add_observer(&other);
    const Eigen::Matrix3d jinv = rig.hand.J.inverse();
    Reidentify reid;
    reid.prior_std = Eigen::MatrixXd::Constant(3, 3, 3 * jinv.cwiseAbs().maxCoeff());
    reid.rng = &rig.rng;
    reid.max = 2;
    reid.only_if_better = only_if_better;
    const FollowResult r = follow(rig.loop, jinv, square(), rig.hand.u0, s, nullptr, &reid);
    ASSERT_FALSE(r.reidentifications.empty());
    const Reidentified& e = r.reidentifications[0];
    EXPECT_TRUE(e.converged);
    EXPECT_GT(e.error_new, e.error_in_use);
    EXPECT_EQ(e.adopted, !only_if_better);
    int reached = 0;
    for (const auto& w : r.results) reached += w.reached;
    if (only_if_better) {
      EXPECT_TRUE(r.outcome.ok()) << r.outcome.message;
      EXPECT_EQ(reached, static_cast<int>(square().waypoints.size()));
      EXPECT_EQ(r.reidentifications.size(), 2u);  // the J^+ in use still mispredicts: it fires again
      for (const Reidentified& f : r.reidentifications) EXPECT_FALSE(f.adopted);
      EXPECT_NEAR(r.reidentifications[1].error_in_use, r.reidentifications[1].prediction_error, 1e-12);  // the same steps
    }
  }
}

// Re-identification needs its draws and a prior's std of J^+'s shape, refused before anything moves.
TEST(Follow, ReidentificationWithoutItsInputsIsRefused) {
  Rig rig;
  Reidentify reid;
  reid.prior_std = Eigen::MatrixXd::Constant(3, 3, 1.0);
  EXPECT_THROW(follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, follow_settings_for_tests(), nullptr, &reid),
               std::invalid_argument);
  reid.rng = &rig.rng;
  reid.prior_std = Eigen::MatrixXd::Constant(3, 2, 1.0);
  EXPECT_THROW(follow(rig.loop, rig.hand.J.inverse(), square(), rig.hand.u0, follow_settings_for_tests(), nullptr, &reid),
               std::invalid_argument);
  EXPECT_EQ(rig.hand.writes_before_read.size(), 0u);
}

TEST(Recorders, WriteEveryOutputOfARun) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / ("ijpf_recorders_" + std::to_string(getpid()));
  fs::create_directories(dir);
  Rig rig;
  RunInfo info;
  info.scenario = "square";
  info.seed = 5;
  info.hal = rig.hand.name();
  info.waypoint_spacing_mm = 0.5;
  MetricsRecorder metrics((dir / "metrics.json").string(), info, nullptr);
  PathCsvRecorder csv((dir / "path.csv").string(), nullptr);
  PathPlotRecorder plot((dir / "path.png").string(), "square");
  JinvRecorder jinv((dir / "jinv.json").string(), info, {"thumb", "right", "left"});
  Log log;
  for (Observer* o : std::vector<Observer*>{&metrics, &csv, &plot, &jinv, &log}) rig.loop.add_observer(o);
  const Identification id = identify(rig.loop, rig.est, rig.rng, IdentifySettings{});
  ASSERT_TRUE(id.outcome.ok());
  const Shape shape = square();
  const FollowResult r = follow(rig.loop, rig.hand.J.inverse(), shape, id.home, follow_settings_for_tests());
  ASSERT_TRUE(r.outcome.ok());

  std::ifstream in((dir / "metrics.json").string());
  ASSERT_TRUE(in);
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_EQ(m["scenario"], "square");
  EXPECT_EQ(m["hal"], "fake");
  EXPECT_EQ(m["identification"]["iterations"], id.iterations);
  EXPECT_EQ(m["identification"]["held_out_moves"], 3);
  EXPECT_EQ(m["waypoints_reached"], static_cast<int>(shape.waypoints.size()));
  EXPECT_EQ(m["waypoints_total"], static_cast<int>(shape.waypoints.size()));
  EXPECT_EQ(m["waypoints_reached_xy_only"], 0);
  EXPECT_EQ(m["control_steps"], r.steps);
  EXPECT_EQ(m["waypoint_error_mm"]["count"], 5);  // the square's corners, its start twice
  EXPECT_EQ(m["resampled_waypoint_error_mm"]["count"], static_cast<int>(shape.waypoints.size()));
  EXPECT_EQ(m["tracking"]["frames"], log.samples);
  EXPECT_EQ(m["tracking"]["lost_frames"], 0);
  for (const char* axis : {"x", "y", "z"}) EXPECT_NEAR(m["stepwise_error_mm"]["step_result"][axis]["mean"].get<double>(), 0.0, 1e-3);
  const auto& lag = m["stepwise_error_mm"]["lag"];
  EXPECT_GE(lag["x"]["mean"].get<double>() + lag["y"]["mean"].get<double>() + lag["z"]["mean"].get<double>(), 0.3);
  // On the square's sides the POM is on the goal path; the largest path error is the first step
  // on the shape, taken from the approach's last waypoint: the approach runs from the centre to
  // the corner (sqrt 2 mm, in three 0.47 mm pieces), its last waypoint 0.47 mm from the corner
  // along the diagonal, 0.47 / sqrt 2 = 1/3 mm from either side.
  EXPECT_NEAR(m["path_error_mm"]["max"].get<double>(), 1.0 / 3, 1e-3);

  // path.csv: the header and one line per control step the loop recorded.
  std::ifstream c((dir / "path.csv").string());
  std::string line;
  std::getline(c, line);
  EXPECT_EQ(line + "\n", PathCsvRecorder::header());
  int lines = 0;
  while (std::getline(c, line)) ++lines;
  EXPECT_EQ(lines, r.steps + 1);  // every step and the last, which finds the path done
  const cv::Mat png = cv::imread((dir / "path.png").string());
  EXPECT_EQ(png.cols, 640);
  std::ifstream j((dir / "jinv.json").string());
  ASSERT_TRUE(j);
  EXPECT_EQ(nlohmann::json::parse(j)["jinv"].size(), 3u);
  // Nothing half-written left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ijpf::scenarios
