#include "ijpf/filter/resample.h"

#include "kernels.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ijpf::filter {

const char* to_string(Resampler r) {
  return r == Resampler::kStratified ? "stratified" : "systematic";
}

// Target i lies in stratum i of width step; for x = cdf[j] / step in stratum k, targets 0..k-1
// are below it, target k is below it when U_k < x - k, and targets above k are not.
void count_targets_below(Resampler kind, const double* cdf, std::size_t j_begin,
                         std::size_t j_end, std::size_t n, double total, std::size_t n_out,
                         const double* uniforms, int32_t* below) {
  if (j_begin >= j_end) return;
  detail::kernels().count_targets_below(cdf + j_begin, j_end - j_begin,
                                        static_cast<double>(n_out) / total, n_out, uniforms,
                                        kind == Resampler::kSystematic, below + j_begin);
  // Every target lies below the total (rounding must not lose the last ones).
  if (j_end == n) below[n - 1] = static_cast<int32_t>(n_out);
}

void indices_from_counts(const int32_t* below, std::size_t n, std::size_t i_begin,
                         std::size_t i_end, int32_t* idx) {
  const std::size_t len = i_end - i_begin;
  std::fill(idx, idx + len, 0);
  // Inputs whose count is below i_begin come before every output of this block.
  std::size_t j = static_cast<std::size_t>(
      std::lower_bound(below, below + n, static_cast<int32_t>(i_begin)) - below);
  const int32_t base = static_cast<int32_t>(j);
  // Histogram of the counts that fall in the block, then a running sum.
  for (; j < n && below[j] < static_cast<int32_t>(i_end); ++j) ++idx[below[j] - i_begin];
  int32_t run = base;
  for (std::size_t m = 0; m < len; ++m) {
    run += idx[m];
    idx[m] = run;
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
  std::vector<double> uniforms(kind == Resampler::kStratified ? n_out : 1);
  rng.fill_uniform(uniforms.data(), uniforms.size());
  std::vector<int32_t> below(n);
  count_targets_below(kind, cdf.data(), 0, n, n, sum, n_out, uniforms.data(), below.data());
  indices_from_counts(below.data(), n, 0, n_out, idx);
  return Status::kOk;
}

}  // namespace ijpf::filter
