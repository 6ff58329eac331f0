// One property suite run against every resampler (counts preserved, a weight of one takes all,
// uniform weights keep every particle once, counts follow the weights, seeded determinism), and
// the degenerate weights that must come back as a status.
#include "ijpf/filter/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace ijpf::filter {

void PrintTo(Resampler r, std::ostream* os) { *os << to_string(r); }

namespace {

class ResamplerProperties : public ::testing::TestWithParam<Resampler> {
 protected:
  std::vector<int32_t> draw(const std::vector<double>& w, uint64_t seed, std::size_t n_out = 0) {
    Rng rng(seed);
    std::vector<int32_t> idx(n_out ? n_out : w.size(), -1);
    EXPECT_EQ(resample(GetParam(), w.data(), w.size(), rng, idx.data(), idx.size()), Status::kOk);
    return idx;
  }
  std::vector<int> counts(const std::vector<int32_t>& idx, std::size_t n) {
    std::vector<int> c(n, 0);
    for (int32_t i : idx) {
      EXPECT_GE(i, 0);
      EXPECT_LT(i, static_cast<int32_t>(n));
      if (i >= 0 && i < static_cast<int32_t>(n)) ++c[i];
    }
    return c;
  }
};

TEST_P(ResamplerProperties, CountsArePreservedAndIndicesSortedInRange) {
  std::vector<double> w(1000);
  Rng rng(1);
  for (double& x : w) x = rng.uniform();
  const auto idx = draw(w, 5);
  ASSERT_EQ(idx.size(), w.size());
  EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
  int total = 0;
  for (int c : counts(idx, w.size())) total += c;
  EXPECT_EQ(total, 1000);
}

TEST_P(ResamplerProperties, AWeightOfOneTakesAll) {
  std::vector<double> w(500, 0.0);
  w[137] = 1.0;
  for (int32_t i : draw(w, 3)) EXPECT_EQ(i, 137);
}

TEST_P(ResamplerProperties, UniformWeightsKeepEveryParticleOnce) {
  std::vector<double> w(777, 2.5);  // unnormalized on purpose
  const auto c = counts(draw(w, 11), w.size());
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c[i], 1) << i;
}

// Both are low-variance schemes: particle i is drawn N w_i times, give or take one (systematic)
// or two (stratified, where neighbouring strata can both land on it).
TEST_P(ResamplerProperties, CountsFollowTheWeights) {
  const std::size_t n = 2000;
  std::vector<double> w(n);
  Rng rng(21);
  double sum = 0;
  for (double& x : w) sum += (x = std::pow(rng.uniform(), 4.0));
  const auto c = counts(draw(w, 8), n);
  const double bound = GetParam() == Resampler::kSystematic ? 1.0 : 2.0;
  for (std::size_t i = 0; i < n; ++i) EXPECT_LT(std::abs(c[i] - n * w[i] / sum), bound) << i;
}

TEST_P(ResamplerProperties, ZeroWeightsAreNeverDrawn) {
  std::vector<double> w(300, 0.0);
  for (std::size_t i = 0; i < w.size(); i += 7) w[i] = 1.0 + i;
  w.back() = 0.0;
  for (int32_t i : draw(w, 4)) EXPECT_GT(w[i], 0.0) << i;
}

TEST_P(ResamplerProperties, SameSeedSameIndices) {
  std::vector<double> w(400);
  Rng rng(2);
  for (double& x : w) x = rng.uniform();
  EXPECT_EQ(draw(w, 99), draw(w, 99));
}

TEST_P(ResamplerProperties, DegenerateWeightsGiveAStatusAndLeaveTheOutputAlone) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<double>> bad = {
      {0.0, 0.0, 0.0}, {1.0, nan, 1.0}, {1.0, -0.5, 1.0}, {1.0, inf, 1.0}, {}};
  for (const auto& w : bad) {
    Rng rng(1);
    std::vector<int32_t> idx(3, -7);
    EXPECT_EQ(resample(GetParam(), w.data(), w.size(), rng, idx.data(), idx.size()),
              Status::kDegenerate);
    for (int32_t i : idx) EXPECT_EQ(i, -7);
  }
}

INSTANTIATE_TEST_SUITE_P(All, ResamplerProperties,
                         ::testing::Values(Resampler::kStratified, Resampler::kSystematic),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace ijpf::filter
