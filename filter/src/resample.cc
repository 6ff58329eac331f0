#include "ijpf/filter/resample.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ijpf::filter {

const char* to_string(Resampler r) {
  return r == Resampler::kStratified ? "stratified" : "systematic";
}

void resample_block(Resampler kind, const double* cdf, std::size_t n, std::size_t n_out,
                    std::size_t begin, std::size_t end, double shared_offset, Rng& block_rng,
                    int32_t* idx) {
  if (begin >= end) return;
  const double total = cdf[n - 1];
  const double step = total / static_cast<double>(n_out);
  std::vector<double> offsets;
  if (kind == Resampler::kStratified) {
    offsets.resize(end - begin);
    block_rng.fill_uniform(offsets.data(), offsets.size());
  }
  auto target = [&](std::size_t i) {
    const double o = kind == Resampler::kStratified ? offsets[i - begin] : shared_offset;
    return (static_cast<double>(i) + o) * step;
  };
  // Start at the first CDF entry above this block's first target, then walk.
  std::size_t j = static_cast<std::size_t>(
      std::upper_bound(cdf, cdf + n, target(begin)) - cdf);
  for (std::size_t i = begin; i < end; ++i) {
    const double t = target(i);
    while (j < n - 1 && cdf[j] <= t) ++j;
    // Rounding can leave the last targets a hair above cdf[n-1]; they take the last particle
    // with non-zero weight.
    std::size_t k = std::min(j, n - 1);
    while (k > 0 && cdf[k] == cdf[k - 1]) --k;
    idx[i - begin] = static_cast<int32_t>(k);
  }
}

Status resample(Resampler kind, const double* w, std::size_t n, Rng& rng, int32_t* idx,
                std::size_t n_out) {
  if (n == 0) return Status::kDegenerate;
  std::vector<double> cdf(n);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(w[i] >= 0.0) || !std::isfinite(w[i])) return Status::kDegenerate;
    sum += w[i];
    cdf[i] = sum;
  }
  if (!(sum > 0.0) || !std::isfinite(sum)) return Status::kDegenerate;
  const double shared = kind == Resampler::kSystematic ? rng.uniform() : 0.0;
  resample_block(kind, cdf.data(), n, n_out, 0, n_out, shared, rng, idx);
  return Status::kOk;
}

}  // namespace ijpf::filter
