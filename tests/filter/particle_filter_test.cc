// The particle filter: initial draw, determinism (seed, threads), agreement of the posterior mode
// with the exact posterior, and bad or degenerate input.
#include "ijpf/filter/particle_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ijpf/filter/linear_posterior.h"
#include "ijpf/filter/synthetic.h"

namespace ijpf::filter {
namespace {

using Weighting = ParticleFilterSettings::Weighting;

ParticleFilterSettings settings(Weighting w, int particles = 10000, int threads = 1) {
  ParticleFilterSettings s;
  s.weighting = w;
  s.particles = particles;
  s.threads = threads;
  return s;
}

// Algorithm 1, line 1: the particles' per-entry mean and std follow the prior within sampling
// error (5 standard errors: s / sqrt(N) for the mean, s / sqrt(2N) for the std).
TEST(ParticleFilter, InitialParticlesFollowThePrior) {
  Rng rng(1);
  const SyntheticSystem sys = make_synthetic_system(6, 5.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  const int n = 20000;
  ParticleFilter pf(prior, settings(Weighting::kPosterior, n), Rng(2));
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(3, 6), sum2 = sum;
  for (int i = 0; i < n; ++i) {
    const Eigen::MatrixXd p = pf.particle(i);
    sum += p;
    sum2 += p.cwiseProduct(p);
  }
  const Eigen::MatrixXd mean = sum / n;
  const Eigen::MatrixXd sd = (sum2 / n - mean.cwiseProduct(mean)).cwiseSqrt();
  for (int a = 0; a < 3; ++a)
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(mean(a, j), prior.mean(a, j), 5 * prior.std(a, j) / std::sqrt(n));
      EXPECT_NEAR(sd(a, j), prior.std(a, j), 5 * prior.std(a, j) / std::sqrt(2.0 * n));
    }
  EXPECT_EQ(pf.estimate(), prior.mean);  // before any move the estimate is the prior mean
}

class EveryWeighting : public ::testing::TestWithParam<Weighting> {};

TEST_P(EveryWeighting, SameSeedSameEstimateDifferentSeedDifferent) {
  Rng rng(4);
  const SyntheticSystem sys = make_synthetic_system(6, 5.0, 0.03, rng);
  const Prior prior = narrow_prior(sys, 0.2, rng);
  const auto moves = sample_moves(sys, 5, rng);
  ParticleFilterSettings s = settings(GetParam(), 3000);
  s.sigma = sys.residual_sigma;
  ParticleFilter a(prior, s, Rng(9)), b(prior, s, Rng(9)), c(prior, s, Rng(10));
  for (const Move& m : moves) {
    a.update(m);
    b.update(m);
    c.update(m);
  }
  EXPECT_EQ(a.estimate(), b.estimate());
  EXPECT_NE(a.estimate(), c.estimate());
}

// Blocks of particles own their random streams and partial sums: two threads give the same bits.
TEST_P(EveryWeighting, ThreadCountDoesNotChangeTheResult) {
  Rng rng(6);
  const SyntheticSystem sys = make_synthetic_system(3, 20.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  const auto moves = sample_moves(sys, 6, rng);
  ParticleFilterSettings s1 = settings(GetParam(), 5000, 1), s2 = settings(GetParam(), 5000, 2);
  s1.sigma = s2.sigma = sys.residual_sigma;
  ParticleFilter one(prior, s1, Rng(3)), two(prior, s2, Rng(3));
  for (const Move& m : moves) {
    one.update(m);
    two.update(m);
  }
  EXPECT_EQ(one.estimate(), two.estimate());
  EXPECT_EQ(one.spread(), two.spread());
}

TEST_P(EveryWeighting, BadInputIsAStatusAndChangesNothing) {
  Rng rng(8);
  const SyntheticSystem sys = make_synthetic_system(3, 5.0, 0.03, rng);
  ParticleFilter pf(narrow_prior(sys, 0.2, rng), settings(GetParam(), 1000), Rng(1));
  const Eigen::MatrixXd before = pf.estimate();
  const Eigen::MatrixXd p0 = pf.particle(0);
  Eigen::Vector3d u(0.01, 0.01, 0.01), chi(1e-4, std::numeric_limits<double>::infinity(), 0);
  EXPECT_EQ(pf.update(u, chi).status, Status::kBadInput);
  u[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(pf.update(u, Eigen::Vector3d(1e-4, 0, 0)).status, Status::kBadInput);
  EXPECT_EQ(pf.update(Eigen::Vector2d(0.01, 0.01), Eigen::Vector3d(1e-4, 0, 0)).status,
            Status::kBadInput);
  EXPECT_EQ(pf.estimate(), before);
  EXPECT_EQ(pf.particle(0), p0);
  EXPECT_EQ(pf.iterations(), 0);
}

// A move no particle can explain: every unnormalized weight underflows to zero in double. The
// log-domain normalization keeps the best particle at weight 1: no NaN, a usable estimate.
TEST_P(EveryWeighting, AllWeightsUnderflowingGivesNoNaN) {
  Rng rng(12);
  const SyntheticSystem sys = make_synthetic_system(3, 5.0, 0.03, rng);
  ParticleFilterSettings s = settings(GetParam(), 2000);
  s.sigma = 1e-6;
  ParticleFilter pf(narrow_prior(sys, 0.2, rng), s, Rng(1));
  // u = 10 rad where the particles predict about 0.02: exp(-(10^2) / (2e-12)) = 0 in double.
  const StepReport r = pf.update(Eigen::Vector3d(10, -10, 10), Eigen::Vector3d(2e-4, 1e-4, 0));
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_TRUE(pf.estimate().allFinite());
  EXPECT_TRUE(pf.spread().allFinite());
}

INSTANTIATE_TEST_SUITE_P(Modes, EveryWeighting,
                         ::testing::Values(Weighting::kPosterior, Weighting::kLatestMove),
                         [](const auto& info) {
                           return std::string(info.param == Weighting::kPosterior ? "Posterior"
                                                                                   : "LatestMove");
                         });

// The posterior mode samples the very posterior that LinearPosterior computes in closed form:
// its mean agrees within a small fraction of the posterior std, its spread within 15%, on a
// badly conditioned 3 x 6 system with a broad prior.
TEST(ParticleFilter, PosteriorModeMatchesTheExactPosterior) {
  Rng rng(21);
  const SyntheticSystem sys = make_synthetic_system(6, 30.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  const auto moves = sample_moves(sys, 6, rng);
  ParticleFilterSettings s = settings(Weighting::kPosterior);
  s.sigma = sys.residual_sigma;
  ParticleFilter pf(prior, s, Rng(5));
  LinearPosterior exact(prior, s.sigma);
  for (const Move& m : moves) {
    ASSERT_EQ(pf.update(m).status, Status::kOk);
    exact.update(m);
  }
  const Eigen::MatrixXd sd = exact.spread();
  for (int a = 0; a < 3; ++a)
    for (int j = 0; j < 6; ++j) {
      EXPECT_LT(std::abs(pf.estimate()(a, j) - exact.estimate()(a, j)), 0.1 * sd(a, j))
          << a << "," << j;
      EXPECT_NEAR(pf.spread()(a, j) / sd(a, j), 1.0, 0.15) << a << "," << j;
    }
}

// Algorithm 1 as written on a broad prior: weights from one move in 18 dimensions select a few
// prior draws that happen to fit it, the roughening shrinks with their spread, and the cloud
// collapses long before the data pin J^+ down (the failure BENCHMARKS.md documents).
TEST(ParticleFilter, LatestMoveWeightingCollapsesOnABroadPrior) {
  Rng rng(31);
  const SyntheticSystem sys = make_synthetic_system(6, 5.0, 0.03, rng);
  const Prior prior = broad_prior(sys, rng);
  const auto moves = sample_moves(sys, 8, rng);
  ParticleFilterSettings s = settings(Weighting::kLatestMove);
  s.sigma = sys.residual_sigma;
  ParticleFilter pf(prior, s, Rng(5));
  LinearPosterior exact(prior, s.sigma);
  double first_ess = 1.0;
  for (const Move& m : moves) {
    const StepReport r = pf.update(m);
    if (r.iteration == 1) first_ess = r.ess_fraction;
    exact.update(m);
  }
  EXPECT_LT(first_ess, 0.01);  // one move leaves fewer than 1% effective particles
  const auto held = sample_moves(sys, 50, rng);
  EXPECT_LT(prediction_error(exact.estimate(), held), 0.2);
  EXPECT_GT(prediction_error(pf.estimate(), held), 3 * prediction_error(exact.estimate(), held));
}

// Equation 8 on known particles: the effective sample size the filter reports equals
// (sum w)^2 / (N sum w^2) with w_i = exp(-r_i^2 / (2 sigma^2)) (Gaussian kernel) or
// exp(-r_i / (2 sigma^2)) (the equation as printed), r_i = ||u - rho_i chi||.
TEST(ParticleFilter, LatestMoveWeightsFollowEquationEight) {
  using Kernel = ParticleFilterSettings::Kernel;
  Rng rng(41);
  const SyntheticSystem sys = make_synthetic_system(3, 4.0, 0.03, rng);
  const Prior prior = narrow_prior(sys, 0.3, rng);
  const Move move = sample_move(sys, rng);
  for (Kernel kernel : {Kernel::kGaussian, Kernel::kEquation8Norm}) {
    ParticleFilterSettings s = settings(Weighting::kLatestMove, 64);
    s.kernel = kernel;
    s.sigma = kernel == Kernel::kGaussian ? 0.004 : 0.05;
    ParticleFilter pf(prior, s, Rng(2));
    double sw = 0.0, sw2 = 0.0;
    for (int i = 0; i < 64; ++i) {
      const double r = (move.u - pf.particle(i) * move.chi_delta).norm();
      const double w = std::exp(-(kernel == Kernel::kGaussian ? r * r : r) / (2 * s.sigma * s.sigma));
      sw += w;
      sw2 += w * w;
    }
    const double expected = sw * sw / sw2 / 64;
    ASSERT_GT(expected, 0.05);  // the check means something only if the weights differ but live
    ASSERT_LT(expected, 0.95);
    EXPECT_NEAR(pf.update(move).ess_fraction, expected, 1e-9);
  }
}

TEST(ParticleFilter, SettingsOutOfRangeAreRejectedWithTheirName) {
  Rng rng(1);
  const Prior prior = narrow_prior(make_synthetic_system(3, 2.0, 0.03, rng), 0.2, rng);
  auto expect_named = [&](ParticleFilterSettings s, const std::string& name) {
    try {
      ParticleFilter pf(prior, s, Rng(1));
      ADD_FAILURE() << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  ParticleFilterSettings s;
  s.particles = 1;
  expect_named(s, "particles");
  s = {};
  s.sigma = -1;
  expect_named(s, "sigma");
  s = {};
  s.threads = 0;
  expect_named(s, "threads");
  s = {};
  s.ess_threshold = 1.5;
  expect_named(s, "ess_threshold");
}

}  // namespace
}  // namespace ijpf::filter
