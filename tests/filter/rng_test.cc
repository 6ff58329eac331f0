// The random streams: determinism, the normal and uniform distributions' moments, and the float
// polynomials of the vectorized Box-Muller checked against libm on the same random bits; the
// weight and Metropolis kernels against the formulas they compute.
#include "ijpf/filter/rng.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "kernels.h"

namespace ijpf::filter {
namespace {

TEST(Rng, SameSeedAndStreamGiveTheSameNumbers) {
  Rng a(42, 3), b(42, 3);
  std::vector<float> za(1000), zb(1000);
  a.fill_normal(za.data(), za.size());
  b.fill_normal(zb.data(), zb.size());
  EXPECT_EQ(za, zb);
  EXPECT_EQ(a.next_u64(), b.next_u64());
  EXPECT_EQ(a.uniform(), b.uniform());
}

TEST(Rng, DifferentStreamsAndSeedsDiffer) {
  Rng a(42, 0), b(42, 1), c(43, 0);
  std::vector<float> za(64), zb(64), zc(64);
  a.fill_normal(za.data(), za.size());
  b.fill_normal(zb.data(), zb.size());
  c.fill_normal(zc.data(), zc.size());
  EXPECT_NE(za, zb);
  EXPECT_NE(za, zc);
}

// Moments of N(0, 1): mean 0, variance 1, fourth moment 3, P(|z| > 2) = 0.0455. Tolerances are
// 5 standard errors for n = 2^20 draws.
TEST(Rng, NormalsHaveStandardNormalMoments) {
  const std::size_t n = 1 << 20;
  std::vector<float> z(n);
  Rng rng(7);
  rng.fill_normal(z.data(), n);
  double m1 = 0, m2 = 0, m4 = 0, beyond2 = 0;
  for (float v : z) {
    m1 += v;
    m2 += double(v) * v;
    m4 += double(v) * v * v * v;
    beyond2 += std::abs(v) > 2.0f;
  }
  m1 /= n;
  m2 /= n;
  m4 /= n;
  beyond2 /= n;
  EXPECT_NEAR(m1, 0.0, 5 * std::sqrt(1.0 / n));
  EXPECT_NEAR(m2, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(m4, 3.0, 5 * std::sqrt(96.0 / n));
  EXPECT_NEAR(beyond2, 0.0455, 5 * std::sqrt(0.0455 * (1 - 0.0455) / n));
}

// Uniform on [0, 1): mean 1/2, variance 1/12, never 1.
TEST(Rng, UniformsHaveUniformMoments) {
  const std::size_t n = 1 << 20;
  std::vector<double> u(n);
  Rng rng(9);
  rng.fill_uniform(u.data(), n);
  double m1 = 0, m2 = 0, lo = 1, hi = 0;
  for (double v : u) {
    m1 += v;
    m2 += v * v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  m1 /= n;
  const double var = m2 / n - m1 * m1;
  EXPECT_NEAR(m1, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(var, 1.0 / 12, 5 * std::sqrt(1.0 / 180 / n));
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
}

// xoshiro256++ as published (Blackman and Vigna), one lane.
uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
uint64_t xoshiro(uint64_t* s) {
  const uint64_t r = rotl(s[0] + s[3], 23) + s[0];
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return r;
}

// Every kernel variant maps the same random bits to the same normals as double-precision libm
// would: radius sqrt(-2 ln u1) with u1 = (bits 41..63 + 1) / 2^23, angle from bits 14..37.
TEST(Rng, BoxMullerPolynomialsMatchLibmForEveryKernel) {
  const detail::Kernels* all[3];
  const int count = detail::available_kernels(all, 3);
  ASSERT_GE(count, 1);
  for (int kv = 0; kv < count; ++kv) {
    SCOPED_TRACE(all[kv]->name);
    constexpr int L = detail::kRngLanes;
    uint64_t state[4 * L], ref[L][4];
    for (int l = 0; l < L; ++l)
      for (int w = 0; w < 4; ++w) state[w * L + l] = ref[l][w] = mix64(l * 4 + w + 1);
    const int blocks = 200;
    std::vector<float> out(blocks * detail::kNormalsPerBlock);
    all[kv]->fill_normal(state, out.data(), blocks);
    double worst = 0.0;
    for (int b = 0; b < blocks; ++b)
      for (int l = 0; l < L; ++l) {
        const uint64_t r = xoshiro(ref[l]);
        const double u1 = static_cast<double>((r >> 41) + 1) * 0x1p-23;
        const double t = (static_cast<double>((r >> 16) & 0x3fffff) + 0.5) * 0x1p-22;
        const double angle = (t - 0.5) * M_PI / 2 + ((r >> 14) & 3) * M_PI / 2;
        const double radius = std::sqrt(-2.0 * std::log(u1));
        worst = std::max(worst, std::abs(out[b * 2 * L + l] - radius * std::cos(angle)));
        worst = std::max(worst, std::abs(out[b * 2 * L + L + l] - radius * std::sin(angle)));
      }
    EXPECT_LT(worst, 5e-6);
  }
}

// The weight exponential of every variant against std::exp, and exactly 0 below exp(-708).
TEST(Kernels, ExponentialMatchesLibm) {
  const detail::Kernels* all[3];
  const int count = detail::available_kernels(all, 3);
  std::vector<double> x(4001), w(4001);
  for (int i = 0; i <= 4000; ++i) x[i] = -750.0 + 750.0 * i / 4000.0;
  for (int kv = 0; kv < count; ++kv) {
    SCOPED_TRACE(all[kv]->name);
    double sum_sq = 0.0;
    const double sum = all[kv]->exp_shifted(x.data(), 0.0, x.size(), w.data(), &sum_sq);
    double ref_sum = 0.0;
    for (int i = 0; i <= 4000; ++i) {
      const double e = x[i] < -708.0 ? 0.0 : std::exp(x[i]);
      ref_sum += e;
      if (e == 0.0) EXPECT_EQ(w[i], 0.0) << x[i];
      else EXPECT_NEAR(w[i] / e, 1.0, 1e-14) << x[i];
    }
    EXPECT_NEAR(sum / ref_sum, 1.0, 1e-14);
  }
}

// A tempering stage's weight sums, of every variant, against std::exp on the same exponents:
// w_i = exp(logw_i + delta l_i - max), with particles of weight 0 (logw = -inf) and a count that
// is not a multiple of the vector width.
TEST(Kernels, TemperedSumsAreTheWeightsSumsAndTheirSlope) {
  const detail::Kernels* all[3];
  const int count = detail::available_kernels(all, 3);
  const std::size_t n = 1003;
  std::vector<double> lw(n), l(n);
  Rng rng(8);
  for (std::size_t i = 0; i < n; ++i) {
    lw[i] = i % 97 == 5 ? -INFINITY : -3.0 * rng.uniform();
    l[i] = -200.0 * rng.uniform() * rng.uniform();
  }
  for (const double delta : {0.0, 1e-3, 0.05, 1.0}) {
    double mx = -INFINITY;
    for (std::size_t i = 0; i < n; ++i) mx = std::max(mx, lw[i] + delta * l[i]);
    long double ref[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      const long double w = std::exp(static_cast<long double>(lw[i]) + delta * l[i] - mx);
      ref[0] += w;
      ref[1] += w * w;
      ref[2] += w * l[i];
      ref[3] += w * w * l[i];
    }
    for (int kv = 0; kv < count; ++kv) {
      SCOPED_TRACE(std::string(all[kv]->name) + " delta " + std::to_string(delta));
      double s[4];
      all[kv]->tempered_sums(lw.data(), l.data(), delta, n, s);
      for (int q = 0; q < 4; ++q) EXPECT_NEAR(s[q] / static_cast<double>(ref[q]), 1.0, 1e-12) << q;
    }
  }
  // Every exponent -inf: no weight at all.
  std::vector<double> none(n, -INFINITY);
  for (int kv = 0; kv < count; ++kv) {
    double s[4] = {1, 1, 1, 1};
    all[kv]->tempered_sums(none.data(), l.data(), 0.5, n, s);
    EXPECT_EQ(s[0], 0.0);
    EXPECT_EQ(s[1], 0.0);
  }
}

// The forgetting's reweight, every variant, against the quadratic form written out in long double
// from its definition, x'Q x - 2 b.x with Q symmetric positive definite: the log weight grows by k
// times it, over a block whose length is not a multiple of 8 (the padded tail).
TEST(Kernels, ForgettingReweightAddsTheQuadraticFormOfThePastMoves) {
  const detail::Kernels* all[3];
  const int count = detail::available_kernels(all, 3);
  for (const int D : {3, 6}) {
    Rng rng(70 + D);
    const std::size_t n = 203, stride = 211;
    Eigen::MatrixXd G(D, D);
    for (int j = 0; j < D; ++j)
      for (int l = 0; l < D; ++l) G(j, l) = (2 * rng.uniform() - 1);
    const Eigen::MatrixXd Q = G * G.transpose() * 400.0;  // like summed chi chi' / sigma^2
    std::vector<double> Qr(D * D), b(D), b2(D);
    for (int j = 0; j < D; ++j) {
      for (int l = 0; l < D; ++l) Qr[j * D + l] = Q(j, l);
      b[j] = 30.0 * (2 * rng.uniform() - 1);
      b2[j] = 2.0 * b[j];
    }
    std::vector<double> rho(D * stride), lw0(n);
    for (double& x : rho) x = 0.05 * (2 * rng.uniform() - 1);
    for (double& w : lw0) w = -rng.uniform();
    const double k = 0.1;
    for (int kv = 0; kv < count; ++kv) {
      SCOPED_TRACE(std::string(all[kv]->name) + " D " + std::to_string(D));
      std::vector<double> lw = lw0;
      all[kv]->forget_reweight(rho.data(), stride, D, Qr.data(), b2.data(), k, n, lw.data());
      for (std::size_t i = 0; i < n; ++i) {
        long double quad = 0, lin = 0;
        for (int j = 0; j < D; ++j) {
          lin += static_cast<long double>(b[j]) * rho[j * stride + i];
          for (int l = 0; l < D; ++l)
            quad += static_cast<long double>(Q(j, l)) * rho[j * stride + i] * rho[l * stride + i];
        }
        const long double expected = lw0[i] + k * (quad - 2 * lin);
        ASSERT_NEAR(lw[i], static_cast<double>(expected), 1e-12 * (1 + std::abs(static_cast<double>(expected)))) << i;
      }
    }
  }
}

// Random-walk Metropolis on a Gaussian row target, every variant, checked against the target's
// density written with its precision matrix P (not the kernels' Cholesky form): the log target
// of each particle, the proposal x + L z, and acceptance exactly when uniform < p(x') / p(x).
TEST(Kernels, MetropolisAcceptsByTheGaussianTargetsRatio) {
  const detail::Kernels* all[3];
  const int count = detail::available_kernels(all, 3);
  for (const int D : {3, 6}) {
    Rng rng(40 + D);
    Eigen::MatrixXd B(D, D);
    for (int j = 0; j < D; ++j)
      for (int k = 0; k < D; ++k) B(j, k) = 2.0 * rng.uniform() - 1.0;
    const Eigen::MatrixXd P = B * B.transpose() + 0.5 * Eigen::MatrixXd::Identity(D, D);
    Eigen::VectorXd mu(D);
    for (int j = 0; j < D; ++j) mu[j] = rng.uniform() - 0.5;
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> U =
        Eigen::LLT<Eigen::MatrixXd>(P).matrixU();
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> L =
        Eigen::MatrixXd::Zero(D, D);
    for (int j = 0; j < D; ++j)
      for (int k = 0; k <= j; ++k) L(j, k) = (D == 3 ? 1.5 : 0.3) * (rng.uniform() - 0.3);
    auto log_p = [&](const Eigen::VectorXd& x) { return -0.5 * (x - mu).dot(P * (x - mu)); };

    const std::size_t n = 1003, stride = 1008;
    std::vector<double> rho0(D * stride), uni(n);
    std::vector<float> z(D * n);
    for (double& x : rho0) x = 2.0 * rng.uniform() - 1.0;
    rng.fill_normal(z.data(), z.size());
    for (double& u : uni) u = rng.uniform();
    for (int kv = 0; kv < count; ++kv) {
      SCOPED_TRACE(std::string(all[kv]->name) + " D " + std::to_string(D));
      std::vector<double> rho = rho0, lt(n);
      all[kv]->row_logtarget(rho.data(), stride, D, U.data(), mu.data(), n, lt.data());
      std::size_t expected = 0, checked = 0;
      std::vector<bool> accept(n), decided(n);
      for (std::size_t i = 0; i < n; ++i) {
        Eigen::VectorXd x(D), zi(D);
        for (int j = 0; j < D; ++j) {
          x[j] = rho0[j * stride + i];
          zi[j] = z[j * n + i];
        }
        EXPECT_NEAR(lt[i], log_p(x), 1e-12 * (1.0 + std::abs(log_p(x))));
        const double ratio = std::exp(log_p(x + L * zi) - log_p(x));
        decided[i] = std::abs(uni[i] - ratio) > 1e-9;  // not at the edge of rounding
        accept[i] = uni[i] < ratio;
        expected += accept[i];
      }
      const std::size_t got = all[kv]->row_metropolis(rho.data(), stride, D, L.data(), z.data(),
                                                      uni.data(), U.data(), mu.data(), n,
                                                      lt.data());
      for (std::size_t i = 0; i < n; ++i) {
        if (!decided[i]) continue;
        ++checked;
        Eigen::VectorXd x(D), zi(D), now(D);
        for (int j = 0; j < D; ++j) {
          x[j] = rho0[j * stride + i];
          zi[j] = z[j * n + i];
          now[j] = rho[j * stride + i];
        }
        const Eigen::VectorXd want = accept[i] ? Eigen::VectorXd(x + L * zi) : x;
        EXPECT_LT((now - want).norm(), 1e-12) << i;
        EXPECT_NEAR(lt[i], log_p(want), 1e-12 * (1.0 + std::abs(log_p(want)))) << i;
      }
      EXPECT_GT(checked, n - 5);
      EXPECT_GT(expected, n / 10);       // the test moves some particles ...
      EXPECT_LT(expected, n - n / 10);   // ... and keeps some
      EXPECT_LE(got > expected ? got - expected : expected - got, n - checked);
    }
  }
}

}  // namespace
}  // namespace ijpf::filter
