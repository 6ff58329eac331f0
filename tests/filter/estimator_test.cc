// What every estimator shares: the prediction error and the convergence tests.
#include "ijpf/filter/estimator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/filter/linear_posterior.h"
#include "ijpf/filter/synthetic.h"

namespace ijpf::filter {
namespace {

TEST(PredictionError, IsTheRelativeRmsOfPredictedMoves) {
  // J^+ = 2 I predicts u = 2 chi; the truth is u = chi, so each prediction is off by |u|.
  std::vector<Move> moves(2);
  moves[0].u = Eigen::Vector3d(3, 0, 0);
  moves[0].chi_delta = Eigen::Vector3d(3, 0, 0);
  moves[1].u = Eigen::Vector3d(0, 4, 0);
  moves[1].chi_delta = Eigen::Vector3d(0, 4, 0);
  EXPECT_DOUBLE_EQ(prediction_error(2 * Eigen::Matrix3d::Identity(), moves), 1.0);
  EXPECT_DOUBLE_EQ(prediction_error(Eigen::Matrix3d::Identity(), moves), 0.0);
}

// Noise-free moves, a prior too broad to predict anything: moves 1 to 3 are mispredicted, three
// moves pin down a 3 x 3 J^+, moves 4, 5 and 6 are predicted exactly, so the prediction test with
// a window of 3 passes at move 6 and not before.
TEST(Convergence, PredictionTestNeedsWindowFreshMovesPredicted) {
  Rng rng(11);
  const SyntheticSystem sys = make_synthetic_system(3, 3.0, 0.0, rng);
  Prior prior;
  prior.mean = Eigen::MatrixXd::Zero(3, 3);
  prior.std = Eigen::MatrixXd::Constant(3, 3, 1e4);
  LinearPosterior est(prior, 1e-9);
  const auto moves = sample_moves(sys, 10, rng);
  const auto reports = run_moves(est, moves, true);
  ASSERT_EQ(reports.size(), 6u);
  for (int i = 0; i < 3; ++i) EXPECT_GT(reports[i].prediction_error, 0.5) << i;
  for (int i = 3; i < 6; ++i) EXPECT_LT(reports[i].prediction_error, 1e-6) << i;
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(reports[i].converged) << i;
  EXPECT_TRUE(reports[5].converged);
  EXPECT_TRUE(est.converged());
}

// Equation 9: the std of the belief below epsilon for `window` updates in a row. The exact
// posterior's std after k identical moves along x is 1 / sqrt(1/s^2 + k x^2 / sigma^2) in
// column 0; the other columns stay at the prior std, so epsilon must cover them.
TEST(Convergence, StdNormTestFollowsEquationNine) {
  Prior prior;
  prior.mean = Eigen::MatrixXd::Zero(3, 3);
  prior.std = Eigen::MatrixXd::Constant(3, 3, 1.0);
  prior.std.col(1).setConstant(1e-3);
  prior.std.col(2).setConstant(1e-3);
  ConvergenceSettings c;
  c.test = ConvergenceSettings::Test::kStdNorm;
  c.window = 3;
  // After k moves of x = sigma, each column-0 std is 1 / sqrt(1 + k); three of them plus six of
  // 1e-3: norm = sqrt(3 / (1 + k) + 6e-6). Below 0.5 from k = 12 on, so converged at 14.
  c.epsilon = 0.5;
  LinearPosterior est(prior, 1.0, c);
  int converged_at = -1;
  for (int k = 1; k <= 20 && converged_at < 0; ++k) {
    est.update(Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(1.0, 0, 0));
    EXPECT_NEAR(est.spread().norm(), std::sqrt(3.0 / (1 + k) + 6e-6), 1e-9);
    if (est.converged()) converged_at = k;
  }
  EXPECT_EQ(converged_at, 14);
}

}  // namespace
}  // namespace ijpf::filter
