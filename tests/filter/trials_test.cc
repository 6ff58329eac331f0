// Statistical acceptance of the estimators (issue 2): 100 seeded synthetic hand-object systems
// each (from seed 2, not the tuning seed 1), cycling over position-only and position-and-rotation inverse Jacobians, well (condition
// 3) and badly (condition 30) conditioned, with tracker noise that gives the truth itself a 3%
// prediction error. Errors are relative RMS errors of predicted actuator moves on 50 held-out
// moves. Label `trials`: a few tens of seconds.
#include <gtest/gtest.h>

#include "ijpf/filter/trials.h"

namespace ijpf::filter {
namespace {

constexpr int kTrials = 100;
// The acceptance runs on systems drawn from seed 2: the settings (epsilon, sigma, the thresholds)
// were chosen on seed 1's systems (`ijpf bench identify`, seed 1: the tuning table in
// BENCHMARKS.md), so seed 1 would test them on the data they were fitted to.
constexpr std::uint64_t kAcceptanceSeed = 2;

TrialSettings acceptance() {
  TrialSettings t;
  t.seed = kAcceptanceSeed;
  return t;
}

// Narrow prior (the truth perturbed by 20% of each entry): the particle filter converges within
// 8 moves and then predicts held-out moves within 10%, in at least 95 of 100 trials.
TEST(Trials, NarrowPriorParticleFilterConvergesAndPredicts) {
  TrialSettings t = acceptance();
  t.prior = TrialSettings::PriorKind::kNarrow;
  t.moves = 8;
  t.stop_when_converged = true;
  int good = 0;
  for (int i = 0; i < kTrials; ++i) {
    const TrialResult r = run_trial(i, t, EstimatorKind::kPosteriorFilter, {});
    const bool ok = r.converged_at > 0 && r.converged_at <= 8 &&
                    r.held_out_error[r.converged_at] < 0.10;
    good += ok;
    if (!ok)
      std::printf("trial %d (dims %d, condition %.1f): converged at %d, held-out error %.3f\n",
                  i, r.pose_dims, r.condition, r.converged_at, r.held_out_error.back());
  }
  std::printf("narrow prior: %d of %d trials converged within 8 moves and predict within 10%%\n",
              good, kTrials);
  EXPECT_GE(good, 95);
}

// Broad prior (std several times the mean): the exact posterior predicts within 20% after 5
// moves in at least 90 trials; the particle filter within 30% after 8 moves in at least 80.
TEST(Trials, BroadPriorExactPosteriorAfterFiveMoves) {
  TrialSettings t = acceptance();
  t.prior = TrialSettings::PriorKind::kBroad;
  t.moves = 5;
  int good = 0;
  for (int i = 0; i < kTrials; ++i)
    good += run_trial(i, t, EstimatorKind::kExact, {}).held_out_error[5] < 0.20;
  std::printf("broad prior, exact posterior: %d of %d within 20%% after 5 moves\n", good, kTrials);
  EXPECT_GE(good, 90);
}

TEST(Trials, BroadPriorParticleFilterAfterEightMoves) {
  TrialSettings t = acceptance();
  t.prior = TrialSettings::PriorKind::kBroad;
  t.moves = 8;
  int good = 0;
  for (int i = 0; i < kTrials; ++i)
    good += run_trial(i, t, EstimatorKind::kPosteriorFilter, {}).held_out_error[8] < 0.30;
  std::printf("broad prior, particle filter: %d of %d within 30%% after 8 moves\n", good, kTrials);
  EXPECT_GE(good, 80);
}

// Algorithm 1 as written, on the narrow prior where it works: after 8 moves its median held-out
// error is under half that of the prior mean it started from. (On the broad prior it collapses:
// see ParticleFilter.LatestMoveWeightingCollapsesOnABroadPrior and BENCHMARKS.md.)
TEST(Trials, NarrowPriorAlgorithmOneAsWrittenLearns) {
  TrialSettings t = acceptance();
  t.prior = TrialSettings::PriorKind::kNarrow;
  t.moves = 8;
  std::vector<double> before, after;
  for (int i = 0; i < 40; ++i) {
    const TrialResult r = run_trial(i, t, EstimatorKind::kPaperFilter, {});
    before.push_back(r.held_out_error[0]);
    after.push_back(r.held_out_error[8]);
  }
  std::printf("narrow prior, algorithm 1 as written: median held-out error %.3f -> %.3f\n",
              quantile(before, 0.5), quantile(after, 0.5));
  EXPECT_LT(quantile(after, 0.5), 0.5 * quantile(before, 0.5));
}

}  // namespace
}  // namespace ijpf::filter
