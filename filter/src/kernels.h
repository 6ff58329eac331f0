// Hot loops of the estimators, compiled once per instruction set (kernels_*.cc) and picked at
// run time by the CPU's features, so one binary runs everywhere and uses AVX-512 where it exists.
//
// Layout: particles are structure-of-arrays. Parameter e (row-major index a * pose_dims + j of the
// actuators x pose_dims inverse Jacobian) of particle i lives at rho[e * stride + i].
// Every kernel works on one contiguous block of particles [0, n) given by base pointers.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ijpf::filter::detail {

// Random streams: 16 interleaved xoshiro256++ lanes, state laid out s[word * 16 + lane].
inline constexpr int kRngLanes = 16;
inline constexpr int kNormalsPerBlock = 2 * kRngLanes;   // one xoshiro step, Box-Muller pairs
inline constexpr int kUniformsPerBlock = kRngLanes;

struct Kernels {
  const char* name;

  // out[0 .. 32 * nblocks): standard normals (float), Box-Muller on float polynomials.
  void (*fill_normal)(uint64_t* state, float* out, std::size_t nblocks);
  // out[0 .. 16 * nblocks): uniform on [0, 1) with 52 random bits.
  void (*fill_uniform)(uint64_t* state, double* out, std::size_t nblocks);

  // out[i] (+)= -scale * sum_a (u[a] - sum_j rho[(a*D+j)*stride + i] * chi[j])^2 over rows
  // [row_begin, row_end). accumulate = false overwrites out.
  void (*move_loglik)(const double* rho, std::size_t stride, int pose_dims, int row_begin,
                      int row_end, const double* u, const double* chi, double scale,
                      std::size_t n, bool accumulate, double* out);

  // w[i] = exp(logw[i] - shift), exactly 0 below exp(-708); returns sum_i w[i] and, when sum_sq
  // is not null, stores sum_i w[i]^2 there.
  double (*exp_shifted)(const double* logw, double shift, std::size_t n, double* w,
                        double* sum_sq);

  // The weights of a tempering stage, w[i] = exp(logw[i] + delta * l[i] - max_i(...)) (exactly 0
  // below exp(-708); all 0 when every exponent is -inf), summed without storing them:
  // sums[0..3] = sum w, sum w^2, sum w l, sum w^2 l (the last two give d ESS / d delta).
  void (*tempered_sums)(const double* logw, const double* l, double delta, std::size_t n,
                        double* sums);

  // Weighted first and second moments about centre c[e] for entries [0, E):
  // s1[e] += sum_i w_i (x - c_e), s2[e] += sum_i w_i (x - c_e)^2.
  void (*moments)(const double* rho, std::size_t stride, int entries, const double* w,
                  const double* centre, std::size_t n, double* s1, double* s2);

  // Weighted cross moments of D entries about c: s[j * D + k] += sum_i w_i (x_j-c_j)(x_k-c_k),
  // j <= k only (upper triangle).
  void (*cross_moments)(const double* rho, std::size_t stride, int dims, const double* w,
                        const double* centre, std::size_t n, double* s);

  // dst[e*dst_stride + i] = src[e*src_stride + idx[i]] + scale[e] * z[e*n + i] (z may be null).
  void (*gather_jitter)(const double* src, std::size_t src_stride, int entries,
                        const int32_t* idx, const float* z, const double* scale, std::size_t n,
                        double* dst, std::size_t dst_stride);

  // Resampler pass 1 (see resample.h) over cdf[0 .. n): below[j] = number of targets
  // (i + U_i) / inv_step below cdf[j], U_i = uniforms[i], or uniforms[0] when shared.
  void (*count_targets_below)(const double* cdf, std::size_t n, double inv_step,
                              std::size_t n_out, const double* uniforms, bool shared,
                              int32_t* below);

  // Log target of one row of D entries for every particle, up to a constant: the linear-Gaussian
  // posterior of the row, prior x moves, written as out[i] = -0.5 |U (x - mu)|^2 with U the
  // upper-triangular (row-major D x D) Cholesky factor of its precision and mu its mean.
  void (*row_logtarget)(const double* rho, std::size_t stride, int dims, const double* U,
                        const double* mu, std::size_t n, double* out);

  // Random-walk Metropolis on one row: proposal x' = x + L z (L lower triangular D x D, z from
  // normals laid out z[j*n + i]); accept when uniform < exp(target(x') - target(x)), the target
  // as row_logtarget's. Updates rho and logtarget in place, returns the number accepted.
  std::size_t (*row_metropolis)(double* rho, std::size_t stride, int dims, const double* L,
                                const float* z, const double* uniform, const double* U,
                                const double* mu, std::size_t n, double* logtarget);

  // The forgetting's reweight of one row of D entries (a filter that forgets, issue 19):
  // lw[i] += k * sum_j x_j (sum_l Q[j * D + l] x_l - b2[j]), x_j = rho[j * stride + i], summed
  // in that order (Q row-major D x D, b2 twice the row's past linear statistic).
  void (*forget_reweight)(const double* rho, std::size_t stride, int dims, const double* Q, const double* b2,
                          double k, std::size_t n, double* lw);
};

// The best kernels this CPU runs; IJPF_SIMD=generic|avx2|avx512 forces one (for comparisons).
const Kernels& kernels();
// All variants this CPU can run, best first (tests compare them).
int available_kernels(const Kernels** out, int max);

}  // namespace ijpf::filter::detail
