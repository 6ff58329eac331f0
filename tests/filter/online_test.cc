// The online estimators (issue 19): on synthetic moves of a known J^+ they converge to it, and
// after a step change in it (a grasp that changed) those that forget track the new one within a
// stated number of moves, while the static posterior, which weighs the old moves as much as the
// new, does not; the static Kalman filter is the exact posterior in another form; updates do not
// allocate (unit).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>

#include "ijpf/filter/linear_posterior.h"
#include "ijpf/filter/online.h"
#include "ijpf/filter/particle_filter.h"
#include "ijpf/filter/synthetic.h"

// Every heap allocation in the process, counted while `counting` is set (Eigen allocates with
// malloc, not operator new). Not under AddressSanitizer, which owns malloc itself.
#if !defined(__SANITIZE_ADDRESS__)
namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* malloc(std::size_t n) {
  if (counting) ++allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  if (counting) ++allocations;
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (counting) ++allocations;
  return __libc_realloc(p, n);
}
#endif

namespace ijpf::filter {
namespace {

double relative_error(const Eigen::MatrixXd& j, const Eigen::MatrixXd& truth) {
  return (j - truth).norm() / truth.norm();
}

SyntheticSystem changed(SyntheticSystem s) {
  // The grasp changed: the POM moves 50% more along x and 40% less along z per actuator rad.
  s.jacobian.row(0) *= 1.5;
  s.jacobian.row(2) *= 0.6;
  s.jinv = s.jacobian.completeOrthogonalDecomposition().pseudoInverse();
  return s;
}

struct Case {
  std::string label;
  std::unique_ptr<Estimator> est;
};

std::vector<Case> estimators(const Prior& prior, double sigma) {
  std::vector<Case> c;
  KalmanSettings rls;
  rls.sigma = sigma;
  rls.forgetting = 0.8;
  c.push_back({"rls", std::make_unique<KalmanJacobian>(prior, rls)});
  KalmanSettings kf;
  kf.sigma = sigma;
  kf.process_std = 2.0;  // rad per m per update: about 5% of a J^+ entry (40 to 100 rad/m)
  c.push_back({"kalman", std::make_unique<KalmanJacobian>(prior, kf)});
  c.push_back({"broyden", std::make_unique<BroydenJacobian>(prior, BroydenSettings{})});
  return c;
}

TEST(KalmanJacobian, StaticIsTheExactPosteriorInCovarianceForm) {
  Rng rng(11);
  const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  KalmanSettings s;
  s.sigma = sys.residual_sigma;
  KalmanJacobian kf(prior, s);
  LinearPosterior exact(prior, sys.residual_sigma);
  EXPECT_EQ(kf.name(), "Kalman filter on J^+ (static)");
  for (const Move& m : sample_moves(sys, 25, rng)) {
    ASSERT_EQ(kf.update(m).status, Status::kOk);
    ASSERT_EQ(exact.update(m).status, Status::kOk);
    EXPECT_LT((kf.estimate() - exact.estimate()).norm(), 1e-9 * exact.estimate().norm());
    for (int a = 0; a < 3; ++a)
      EXPECT_LT((kf.covariance(a) - exact.covariance(a)).norm(), 1e-9 * exact.covariance(a).norm());
  }
}

TEST(OnlineEstimators, ConvergeToAKnownJinvFromABroadPrior) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rng rng(seed);
    const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.03, rng);
    const Prior prior = broad_prior(sys, rng);
    const std::vector<Move> moves = sample_moves(sys, 30, rng);
    for (Case& c : estimators(prior, sys.residual_sigma)) {
      for (const Move& m : moves) ASSERT_EQ(c.est->update(m).status, Status::kOk);
      // 3% tracker noise: within 10% of the truth after 30 moves (10 times the unknowns / 3).
      EXPECT_LT(relative_error(c.est->estimate(), sys.jinv), 0.10) << c.label << " seed " << seed;
    }
  }
}

TEST(OnlineEstimators, ThoseThatForgetTrackAStepChangeTheStaticPosteriorDoesNot) {
  // Moves after the change until the estimate is within 10% of the new J^+, the worst of 20
  // trials at most (measured at 3% tracker noise, median and worst: rls 14 and 16, kalman 11 and
  // 18, broyden 13 and 33: a rank-one update learns only along each move's chi).
  const std::map<std::string, int> within = {{"rls", 20}, {"kalman", 22}, {"broyden", 40}};
  constexpr int kMoves = 60;
  std::map<std::string, int> worst;
  std::map<std::string, std::vector<int>> all;
  int static_slow = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rng rng(200 + seed);
    const SyntheticSystem before = make_synthetic_system(3, 3.0, 0.03, rng);
    const SyntheticSystem after = changed(before);
    ASSERT_GT(relative_error(before.jinv, after.jinv), 0.2);
    const Prior prior = broad_prior(before, rng);
    const std::vector<Move> first = sample_moves(before, 30, rng), second = sample_moves(after, kMoves, rng);
    std::vector<Case> cases = estimators(prior, before.residual_sigma);
    for (Case& c : cases) {
      for (const Move& m : first) c.est->update(m);
      int n = 0;
      while (n < kMoves && relative_error(c.est->estimate(), after.jinv) >= 0.10) c.est->update(second[n++]);
      worst[c.label] = std::max(worst[c.label], n);
      all[c.label].push_back(n);
    }
    LinearPosterior exact(prior, before.residual_sigma);
    for (const Move& m : first) exact.update(m);
    for (int n = 0; n < 14; ++n) exact.update(second[n]);
    static_slow += relative_error(exact.estimate(), after.jinv) >= 0.10;
  }
  for (const auto& [label, n] : worst) {
    std::vector<int> v = all[label];
    std::sort(v.begin(), v.end());
    std::printf("%s: within 10%% of the new J^+ after %d moves (median of 20 trials), at most %d\n", label.c_str(),
                v[v.size() / 2], n);
    EXPECT_LE(n, within.at(label)) << label;
  }
  // 30 old moves against 14 new: the static posterior is still between the two on nearly every trial.
  std::printf("static posterior: more than 10%% off after 14 moves in %d of 20 trials\n", static_slow);
  EXPECT_GE(static_slow, 18);
}

TEST(OnlineEstimators, UpdatesDoNotAllocate) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer owns malloc";
#else
  Rng rng(5);
  const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  const std::vector<Move> moves = sample_moves(sys, 200, rng);
  counting = true;  // the counter sees Eigen's allocations
  { const Eigen::MatrixXd probe = Eigen::MatrixXd::Random(8, 8); }
  counting = false;
  ASSERT_GT(allocations.load(), 0);
  for (Case& c : estimators(prior, sys.residual_sigma)) {
    c.est->update(moves[0]);
    allocations = 0;
    counting = true;
    for (const Move& m : moves) c.est->update(m);
    counting = false;
    EXPECT_EQ(allocations.load(), 0) << c.label;
  }
#endif
}

TEST(OnlineEstimators, BadSettingsAreRefusedByName) {
  Rng rng(3);
  const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  auto refused = [&](auto make, const std::string& says) {
    try {
      make();
      ADD_FAILURE() << "accepted; expected " << says;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  KalmanSettings k;
  k.forgetting = 0;
  refused([&] { KalmanJacobian x(prior, k); }, "forgetting");
  k = {};
  k.process_std = -1;
  refused([&] { KalmanJacobian x(prior, k); }, "process_std");
  k = {};
  k.sigma = NAN;
  refused([&] { KalmanJacobian x(prior, k); }, "sigma");
  BroydenSettings b;
  b.gain = 2;
  refused([&] { BroydenJacobian x(prior, b); }, "gain");
  // and a move that is not a number changes nothing
  BroydenJacobian br(prior, {});
  const Eigen::MatrixXd j0 = br.estimate();
  EXPECT_EQ(br.update(Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d(1e-3, 0, 0)).status, Status::kBadInput);
  EXPECT_EQ(br.estimate(), j0);
}

// The grasp turned: the POM moves as before but about the camera's z axis turned a quarter turn.
SyntheticSystem turned(SyntheticSystem s) {
  Eigen::Matrix3d rz;
  rz << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  s.jacobian = rz * s.jacobian;
  s.jinv = s.jacobian.completeOrthogonalDecomposition().pseudoInverse();
  return s;
}

// The trigger at its defaults, at the twin's noise: its window's error on the twin's training
// paths whose grasp held had a median of 0.16 to 0.59 (seed to seed) at the shipped spacing, so
// the steps here carry tracker noise of 0.6 (the truth predicts them within 60%). On noise alone
// it never fires in 20 trials of 2,000 steps; after the grasp turns a quarter turn it fires
// within the window's steps and a few more, on every trial.
TEST(PredictionTrigger, FiresOnAStepChangeAndNotOnTheTwinsNoise) {
  const TriggerSettings ts;  // the defaults
  int fired_on_noise = 0, latest = 0;
  double worst_noise = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rng rng(400 + seed);
    const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.6, rng);
    PredictionTrigger trigger(ts);
    for (const Move& m : sample_moves(sys, 2000, rng)) {
      fired_on_noise += trigger.observe(sys.jinv, m.u, m.chi_delta);
      if (std::isfinite(trigger.error())) worst_noise = std::max(worst_noise, trigger.error());
    }
    const SyntheticSystem after = turned(sys);
    int n = 0;
    bool fired = false;
    for (const Move& m : sample_moves(after, 200, rng)) {
      ++n;
      if ((fired = trigger.observe(sys.jinv, m.u, m.chi_delta))) break;
    }
    EXPECT_TRUE(fired) << "seed " << seed;
    EXPECT_GT(trigger.fired_error(), ts.threshold);
    EXPECT_EQ(trigger.steps(), 0);  // a fresh window after firing
    latest = std::max(latest, n);
  }
  std::printf("noise alone: %d fired, the window's error at most %.3f; the turned grasp: fired after %d steps at most\n",
              fired_on_noise, worst_noise, latest);
  EXPECT_EQ(fired_on_noise, 0);
  EXPECT_LE(latest, ts.window + 12);
}

TEST(PredictionTrigger, IsTheRelativeErrorOverItsWindowAndRefusesBadInput) {
  PredictionTrigger t({0.5, 2});
  const Eigen::Matrix3d jinv = Eigen::Matrix3d::Identity();
  EXPECT_TRUE(std::isnan(t.error()));
  EXPECT_FALSE(t.observe(jinv, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 0, 0)));  // predicted exactly
  EXPECT_FALSE(t.observe(jinv, Eigen::Vector3d(0, 2, 0), Eigen::Vector3d(0, 1, 0)));  // residual 1 of 2
  // sqrt((0 + 1) / (1 + 4)): a ratio of sums
  EXPECT_NEAR(t.error(), std::sqrt(1.0 / 5.0), 1e-12);
  EXPECT_FALSE(t.observe(jinv, Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d(0, 1, 0)));  // left out
  EXPECT_FALSE(t.observe(jinv, Eigen::Vector2d(1, 0), Eigen::Vector3d(0, 1, 0)));
  EXPECT_NEAR(t.error(), std::sqrt(1.0 / 5.0), 1e-12);
  // The oldest step leaves the window: (1 + 1) / (4 + 1) = 0.4, over 0.5^2: it fires.
  EXPECT_TRUE(t.observe(jinv, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0)));
  EXPECT_NEAR(t.fired_error(), std::sqrt(2.0 / 5.0), 1e-12);
  EXPECT_EQ(t.steps(), 0);
  EXPECT_THROW(PredictionTrigger({0.0, 5}), std::invalid_argument);
  EXPECT_THROW(PredictionTrigger({1.0, 0}), std::invalid_argument);
#if !defined(__SANITIZE_ADDRESS__)
  const Eigen::MatrixXd j = jinv;  // sized before counting, as the follower's are
  const Eigen::VectorXd u = Eigen::Vector3d(1, 0, 0), chi = Eigen::Vector3d(1, 0, 0);
  allocations = 0;
  counting = true;
  for (int k = 0; k < 100; ++k) t.observe(j, u, chi);
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
#endif
}

// The window that judges a re-identified J^+: the trigger's measure over the last `window` steps
// pushed, whatever J^+ is asked about, and it keeps them when the trigger clears.
TEST(StepWindow, IsTheTriggersMeasureOverItsLastStepsForAnyJinv) {
  StepWindow w(3, 3, 2);
  const Eigen::Matrix3d one = Eigen::Matrix3d::Identity();
  EXPECT_TRUE(std::isnan(w.relative_error(one)));  // nothing held
  EXPECT_TRUE(w.push(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(w.push(Eigen::Vector3d(0, 2, 0), Eigen::Vector3d(0, 1, 0)));
  EXPECT_NEAR(w.relative_error(one), std::sqrt(1.0 / 5.0), 1e-12);  // as the trigger's test above
  // J^+ = diag(1, 2, 1) predicts both exactly; J^+ = 0 predicts no move: error 1.
  EXPECT_NEAR(w.relative_error(Eigen::Vector3d(1, 2, 1).asDiagonal().toDenseMatrix()), 0.0, 1e-12);
  EXPECT_NEAR(w.relative_error(Eigen::Matrix3d::Zero()), 1.0, 1e-12);
  // Bad steps are left out; a third step pushes the first out.
  EXPECT_FALSE(w.push(Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d(1, 0, 0)));
  EXPECT_FALSE(w.push(Eigen::Vector2d(1, 0), Eigen::Vector3d(1, 0, 0)));
  EXPECT_EQ(w.size(), 2);
  EXPECT_TRUE(w.push(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0)));
  EXPECT_NEAR(w.relative_error(one), std::sqrt(2.0 / 5.0), 1e-12);
  // A J^+ of the wrong shape or not finite is not judged.
  EXPECT_TRUE(std::isnan(w.relative_error(Eigen::MatrixXd::Identity(3, 2))));
  Eigen::Matrix3d nan = one;
  nan(0, 0) = NAN;
  EXPECT_TRUE(std::isnan(w.relative_error(nan)));
  EXPECT_THROW(StepWindow(0, 3, 2), std::invalid_argument);
  EXPECT_THROW(StepWindow(3, 3, 0), std::invalid_argument);
#if !defined(__SANITIZE_ADDRESS__)
  const Eigen::MatrixXd j = one;
  const Eigen::VectorXd u = Eigen::Vector3d(1, 0, 0), chi = Eigen::Vector3d(1, 0, 0);
  allocations = 0;
  counting = true;
  double sum = 0;
  for (int k = 0; k < 100; ++k) w.push(u, chi), sum += w.relative_error(j);
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
  EXPECT_GT(sum, 0);
#endif
}

// Re-identification hands an online estimator what it found: its estimate and spread become the
// belief's, and the convergence test starts again; Algorithm 1 as printed cannot and says so.
TEST(OnlineEstimators, RestartFromABeliefAndAlgorithm1AsPrintedCannot) {
  Rng rng(9);
  const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  Prior belief = narrow_prior(sys, 0.05, rng);
  for (Case& c : estimators(prior, sys.residual_sigma)) {
    for (const Move& m : sample_moves(sys, 30, rng)) c.est->update(m);
    ASSERT_TRUE(c.est->converged()) << c.label;
    ASSERT_TRUE(c.est->restart(belief)) << c.label;
    EXPECT_EQ(c.est->estimate(), belief.mean) << c.label;
    EXPECT_TRUE(c.est->spread().isApprox(belief.std, 1e-12)) << c.label;
    EXPECT_FALSE(c.est->converged()) << c.label;
    Prior wrong = belief;
    wrong.std = Eigen::MatrixXd::Ones(2, 3);
    EXPECT_FALSE(c.est->restart(wrong)) << c.label;
    EXPECT_EQ(c.est->estimate(), belief.mean) << c.label;
  }
  // The posterior particle filter draws its particles afresh from the belief: its estimate and
  // spread are the belief's within the draws' error (std / sqrt(N) for the mean).
  ParticleFilterSettings ps;
  ps.particles = 4000;
  ps.sigma = sys.residual_sigma;
  ParticleFilter pf(prior, ps, Rng(3));
  for (const Move& m : sample_moves(sys, 10, rng)) pf.update(m);
  ASSERT_TRUE(pf.restart(belief));
  EXPECT_FALSE(pf.converged());
  for (int a = 0; a < 3; ++a)
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(pf.estimate()(a, j), belief.mean(a, j), 5 * belief.std(a, j) / std::sqrt(4000.0));
      EXPECT_NEAR(pf.spread()(a, j), belief.std(a, j), 0.1 * belief.std(a, j));
    }
  Prior flat = belief;
  flat.std(0, 0) = 0;
  EXPECT_FALSE(pf.restart(flat));
  // Algorithm 1 as printed keeps no history to restart from.
  ps.weighting = ParticleFilterSettings::Weighting::kLatestMove;
  ps.particles = 100;
  ParticleFilter latest(prior, ps, Rng(3));
  const Eigen::MatrixXd before = latest.estimate();
  EXPECT_FALSE(latest.restart(belief));
  EXPECT_EQ(latest.estimate(), before);
}

// The posterior particle filter learning on with forgetting (issue 19): its target is the prior
// times the likelihood of the moves, the one k moves old raised to lambda^k, a Gaussian known in
// closed form per row of J^+: precision sum lambda^k chi chi' / sigma^2 + diag(1 / prior std^2),
// mean its inverse times (sum lambda^k chi u_a / sigma^2 + prior mean / prior std^2). After 30
// moves of one system and 20 of a changed one, its estimate is that mean within a quarter of the
// target's std (measured: 0.07 at most over the 5 trials; the filter without forgetting is up to
// 26 stds away), and within 10% of the new J^+; without forgetting it is still between the two.
TEST(ParticleFilterOnline, WithForgettingItIsThePosteriorOfTheForgottenMoves) {
  constexpr double kLambda = 0.8;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rng rng(300 + seed);
    const SyntheticSystem before = make_synthetic_system(3, 3.0, 0.03, rng);
    const SyntheticSystem after = changed(before);
    const Prior prior = broad_prior(before, rng);
    std::vector<Move> moves = sample_moves(before, 30, rng);
    for (const Move& m : sample_moves(after, 20, rng)) moves.push_back(m);
    ParticleFilterSettings ps;
    ps.particles = 4000;
    ps.sigma = before.residual_sigma;
    ps.forgetting = kLambda;
    ParticleFilter pf(prior, ps, Rng(seed));
    ps.forgetting = 1.0;
    ParticleFilter full(prior, ps, Rng(seed));
    for (const Move& m : moves) {
      ASSERT_EQ(pf.update(m).status, Status::kOk);
      ASSERT_EQ(full.update(m).status, Status::kOk);
    }
    const double s2 = before.residual_sigma * before.residual_sigma;
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
      Eigen::Vector3d h = Eigen::Vector3d::Zero();
      double w = 1;
      for (int k = static_cast<int>(moves.size()) - 1; k >= 0; --k, w *= kLambda) {
        P += w * moves[k].chi_delta * moves[k].chi_delta.transpose() / s2;
        h += w * moves[k].chi_delta * moves[k].u[a] / s2;
      }
      for (int j = 0; j < 3; ++j) {
        const double inv = 1.0 / (prior.std(a, j) * prior.std(a, j));
        P(j, j) += inv;
        h[j] += prior.mean(a, j) * inv;
      }
      const Eigen::Vector3d mean = P.ldlt().solve(h);
      const Eigen::Vector3d sd = P.inverse().diagonal().cwiseSqrt();
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(pf.estimate()(a, j), mean[j], 0.25 * sd[j]) << "seed " << seed << " row " << a << " col " << j;
    }
    EXPECT_LT(relative_error(pf.estimate(), after.jinv), 0.10) << "seed " << seed;
    EXPECT_GT(relative_error(full.estimate(), after.jinv), 0.10) << "seed " << seed;
  }
  // Allocation-free after its first update, as the other online estimators are (single thread).
#if !defined(__SANITIZE_ADDRESS__)
  {
    Rng rng(7);
    const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.03, rng);
    const Prior prior = broad_prior(sys, rng);
    const std::vector<Move> moves = sample_moves(sys, 40, rng);
    ParticleFilterSettings ps;
    ps.particles = 1000;
    ps.sigma = sys.residual_sigma;
    ps.forgetting = kLambda;
    ParticleFilter pf(prior, ps, Rng(7));
    pf.update(moves[0]);
    allocations = 0;
    counting = true;
    for (const Move& m : moves) pf.update(m);
    counting = false;
    EXPECT_EQ(allocations.load(), 0);
  }
#endif
  ParticleFilterSettings bad;
  bad.forgetting = 0;
  Rng rng(1);
  const Prior prior = broad_prior(make_synthetic_system(3, 3.0, 0.03, rng), rng);
  EXPECT_THROW(ParticleFilter(prior, bad, Rng(1)), std::invalid_argument);
  bad.forgetting = 0.9;
  bad.weighting = ParticleFilterSettings::Weighting::kLatestMove;
  EXPECT_THROW(ParticleFilter(prior, bad, Rng(1)), std::invalid_argument);
}

}  // namespace
}  // namespace ijpf::filter
