// Resamplers (Labbe, "Kalman and Bayesian Filters in Python", chapter 12; Douc and Cappe 2005).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/rng.h"

namespace ijpf::filter {

enum class Resampler {
  kStratified,  // the paper's: one uniform draw in each of N equal strata of the weight CDF
  kSystematic,  // one uniform offset shared by all strata
};
const char* to_string(Resampler r);

// Draws n_out indices into [0, n) with probabilities proportional to weights (which need not be
// normalized). The indices come out sorted. Weights that are negative, NaN or infinite, or that
// sum to zero, give kDegenerate and leave idx untouched.
Status resample(Resampler kind, const double* weights, std::size_t n, Rng& rng, int32_t* idx,
                std::size_t n_out);

// The same for block [begin, end) of the output only, given the inclusive prefix sums `cdf` of
// the weights (cdf[n - 1] = total) and that block's own generator: lets threads resample blocks
// independently with a result that does not depend on how blocks are spread over threads.
void resample_block(Resampler kind, const double* cdf, std::size_t n, std::size_t n_out,
                    std::size_t begin, std::size_t end, double shared_offset, Rng& block_rng,
                    int32_t* idx);

}  // namespace ijpf::filter
