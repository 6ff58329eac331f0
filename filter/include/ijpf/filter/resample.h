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

// The same in two passes that threads can split by blocks with no shared writes and no branch per
// draw (the particle filter's path; resample() runs both over the whole range). Targets are
// t_i = (i + U_i) * total / n_out with U_i = uniforms[i] (stratified) or uniforms[0] for every i
// (systematic); target i picks the first input j with cdf[j] > t_i.
//
// Pass 1, inputs [j_begin, j_end), given the inclusive prefix sums cdf[j] of the weights (the
// last one equal to total): below[j] = number of targets below cdf[j]. It reads cdf[j] only.
void count_targets_below(Resampler kind, const double* cdf, std::size_t j_begin,
                         std::size_t j_end, std::size_t n, double total, std::size_t n_out,
                         const double* uniforms, int32_t* below);
// Pass 2, outputs [i_begin, i_end): idx[i] = number of inputs j with below[j] <= i, written to
// idx[0 .. i_end - i_begin). Reads all of below (non-decreasing).
void indices_from_counts(const int32_t* below, std::size_t n, std::size_t i_begin,
                         std::size_t i_end, int32_t* idx);

}  // namespace ijpf::filter
