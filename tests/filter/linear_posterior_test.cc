// The exact posterior against closed forms of Bayesian linear regression.
#include "ijpf/filter/linear_posterior.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "ijpf/filter/synthetic.h"

namespace ijpf::filter {
namespace {

Prior make_prior(const Eigen::MatrixXd& mean, const Eigen::MatrixXd& sd) {
  Prior p;
  p.mean = mean;
  p.std = sd;
  p.actuators = {"a0", "a1", "a2"};
  return p;
}

// A move along x only informs column 0. For entry (a, 0) the scalar conjugate update holds:
// precision 1/s^2 + x^2/sigma^2, mean (m/s^2 + x u_a/sigma^2) / precision; the other columns
// keep their prior.
TEST(LinearPosterior, OneMoveMatchesTheScalarConjugateUpdate) {
  Eigen::MatrixXd mean(3, 3), sd(3, 3);
  mean << 100, 5, -5, -50, 2, 3, 20, 0, 1;
  sd << 30, 10, 10, 40, 10, 10, 25, 10, 10;
  const double sigma = 0.002, x = 2e-4;
  LinearPosterior est(make_prior(mean, sd), sigma);
  Eigen::Vector3d u(0.01, -0.02, 0.005), chi(x, 0, 0);
  ASSERT_EQ(est.update(u, chi).status, Status::kOk);
  for (int a = 0; a < 3; ++a) {
    const double s2 = sd(a, 0) * sd(a, 0);
    const double prec = 1 / s2 + x * x / (sigma * sigma);
    EXPECT_NEAR(est.estimate()(a, 0), (mean(a, 0) / s2 + x * u[a] / (sigma * sigma)) / prec, 1e-9);
    EXPECT_NEAR(est.spread()(a, 0), 1 / std::sqrt(prec), 1e-9);
    EXPECT_NEAR(est.estimate()(a, 1), mean(a, 1), 1e-9);
    EXPECT_NEAR(est.spread()(a, 2), sd(a, 2), 1e-9);
  }
}

// Noise-free moves in general position with a very broad prior: three moves pin down a 3 x 3
// inverse Jacobian, which is then J^-1.
TEST(LinearPosterior, ThreeExactMovesRecoverTheInverse) {
  Rng rng(3);
  const SyntheticSystem sys = make_synthetic_system(3, 4.0, 0.0, rng);
  LinearPosterior est(make_prior(Eigen::MatrixXd::Zero(3, 3), Eigen::MatrixXd::Constant(3, 3, 1e4)),
                      1e-9);
  for (int i = 0; i < 3; ++i) est.update(sample_move(sys, rng));
  const Eigen::MatrixXd truth = sys.jacobian.inverse();
  EXPECT_LT((est.estimate() - truth).norm() / truth.norm(), 1e-6);
}

// Bayes' rule does not care about the order of the data.
TEST(LinearPosterior, OrderOfMovesDoesNotMatter) {
  Rng rng(5);
  const SyntheticSystem sys = make_synthetic_system(6, 10.0, 0.05, rng);
  const Prior prior = broad_prior(sys, rng);
  const auto moves = sample_moves(sys, 6, rng);
  LinearPosterior fwd(prior, sys.residual_sigma), back(prior, sys.residual_sigma);
  for (int i = 0; i < 6; ++i) {
    fwd.update(moves[i]);
    back.update(moves[5 - i]);
  }
  EXPECT_LT((fwd.estimate() - back.estimate()).norm(), 1e-9 * fwd.estimate().norm());
}

TEST(LinearPosterior, BadInputIsAStatusAndChangesNothing) {
  LinearPosterior est(make_prior(Eigen::MatrixXd::Ones(3, 3), Eigen::MatrixXd::Ones(3, 3)), 0.1);
  const Eigen::MatrixXd before = est.estimate();
  Eigen::Vector3d u(0.01, 0.0, 0.0);
  Eigen::Vector3d chi(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  EXPECT_EQ(est.update(u, chi).status, Status::kBadInput);
  EXPECT_EQ(est.update(u, Eigen::VectorXd::Zero(6)).status, Status::kBadInput);
  EXPECT_EQ(est.estimate(), before);
  EXPECT_EQ(est.iterations(), 0);
}

}  // namespace
}  // namespace ijpf::filter
