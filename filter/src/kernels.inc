// Kernel bodies, included by kernels_generic.cc, kernels_avx2.cc and kernels_avx512.cc, each
// compiled with its own -march and its own IJPF_KERNEL_NS. Everything here has internal linkage
// and uses only builtins: an inline function shared with other translation units could be merged
// by the linker into its AVX-512 copy and then run on a CPU without it.
//
// The loops are written for the auto-vectorizer: straight-line bodies, selects as bit masks,
// fixed trip counts (templates on the pose dimension), no calls into libm.

#include <cstddef>
#include <cstdint>

#include "kernels.h"

namespace ijpf::filter::detail::IJPF_KERNEL_NS {
namespace {

constexpr int L = kRngLanes;

inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
inline float as_float(uint32_t u) { float f; __builtin_memcpy(&f, &u, 4); return f; }
inline uint32_t as_u32(float f) { uint32_t u; __builtin_memcpy(&u, &f, 4); return u; }
inline double as_double(uint64_t u) { double d; __builtin_memcpy(&d, &u, 8); return d; }
inline uint64_t as_u64(double d) { uint64_t u; __builtin_memcpy(&u, &d, 8); return u; }

// One xoshiro256++ step of every lane (Blackman and Vigna), r[l] = output of lane l.
inline void xoshiro_step(uint64_t* __restrict s, uint64_t* __restrict r) {
  uint64_t* s0 = s;
  uint64_t* s1 = s + L;
  uint64_t* s2 = s + 2 * L;
  uint64_t* s3 = s + 3 * L;
  for (int l = 0; l < L; ++l) {
    uint64_t a = s0[l], b = s1[l], c = s2[l], d = s3[l];
    r[l] = rotl(a + d, 23) + a;
    const uint64_t t = b << 17;
    c ^= a;
    d ^= b;
    b ^= c;
    a ^= d;
    c ^= t;
    d = rotl(d, 45);
    s0[l] = a;
    s1[l] = b;
    s2[l] = c;
    s3[l] = d;
  }
}

void fill_normal(uint64_t* __restrict state, float* __restrict out, std::size_t nblocks) {
  alignas(64) uint64_t r[L];
  for (std::size_t blk = 0; blk < nblocks; ++blk) {
    xoshiro_step(state, r);
    float* o = out + blk * kNormalsPerBlock;
    for (int l = 0; l < L; ++l) {
      // Radius: u1 in (0, 1] from 23 bits, so |z| <= sqrt(2 ln 2^23) = 5.65 (tails beyond
      // 5.65 sigma, probability 1.6e-8, are cut; harmless for roughening and proposals).
      const float u1 = static_cast<float>(static_cast<int32_t>((r[l] >> 41) + 1)) * 0x1p-23f;
      // ln(u1): Cephes logf (about 1 ulp), branch-free.
      const uint32_t bits = as_u32(u1);
      int32_t e = static_cast<int32_t>((bits >> 23) & 0xffu) - 126;
      const float m = as_float((bits & 0x807fffffu) | 0x3f000000u);
      const uint32_t small = 0u - static_cast<uint32_t>(m < 0.707106781186547524f);
      e -= static_cast<int32_t>(small & 1u);
      const float x = (m - 1.0f) + as_float(as_u32(m) & small);
      const float z = x * x;
      float y = 7.0376836292E-2f;
      y = y * x - 1.1514610310E-1f;
      y = y * x + 1.1676998740E-1f;
      y = y * x - 1.2420140846E-1f;
      y = y * x + 1.4249322787E-1f;
      y = y * x - 1.6668057665E-1f;
      y = y * x + 2.0000714765E-1f;
      y = y * x - 2.4999993993E-1f;
      y = y * x + 3.3333331174E-1f;
      y = y * x * z;
      const float fe = static_cast<float>(e);
      y += -2.12194440e-4f * fe;
      y += -0.5f * z;
      const float ln_u1 = x + y + 0.693359375f * fe;
      const float radius = __builtin_sqrtf(-2.0f * ln_u1);
      // Angle: 22 bits give phi in (-pi/4, pi/4), 2 bits the quadrant; Cephes sinf/cosf.
      const float t =
          (static_cast<float>(static_cast<int32_t>((r[l] >> 16) & 0x3fffffu)) + 0.5f) * 0x1p-22f;
      const float ph = (t - 0.5f) * 1.57079632679489662f;
      const float pp = ph * ph;
      const float sn =
          ((-1.9515295891E-4f * pp + 8.3321608736E-3f) * pp - 1.6666654611E-1f) * pp * ph + ph;
      const float cs = ((2.443315711809948E-5f * pp - 1.388731625493765E-3f) * pp +
                        4.166664568298827E-2f) * pp * pp - 0.5f * pp + 1.0f;
      // Rotate (cos, sin) by the quadrant q * 90 degrees.
      const uint32_t q = static_cast<uint32_t>(r[l] >> 14) & 3u;
      const uint32_t swap = 0u - (q & 1u);
      const float p0 = as_float((as_u32(sn) & swap) | (as_u32(cs) & ~swap));
      const float p1 = as_float((as_u32(cs) & swap) | (as_u32(sn) & ~swap));
      o[l] = radius * as_float(as_u32(p0) ^ (((q + 1u) & 2u) << 30));
      o[L + l] = radius * as_float(as_u32(p1) ^ ((q & 2u) << 30));
    }
  }
}

void fill_uniform(uint64_t* __restrict state, double* __restrict out, std::size_t nblocks) {
  alignas(64) uint64_t r[L];
  for (std::size_t blk = 0; blk < nblocks; ++blk) {
    xoshiro_step(state, r);
    double* o = out + blk * kUniformsPerBlock;
    // 52 random mantissa bits under exponent 0: [1, 2) minus 1.
    for (int l = 0; l < L; ++l) o[l] = as_double((r[l] >> 12) | 0x3ff0000000000000ull) - 1.0;
  }
}

// exp(x) for x <= 0 (weights, acceptance ratios), relative error below 1e-15; 0 below -708.
inline double exp_nonpositive(double x) {
  const double xc = x < -708.0 ? -708.0 : x;
  const double kd = xc * 1.4426950408889634 + 6755399441055744.0;  // 1.5 * 2^52: round
  const uint64_t kbits = as_u64(kd);
  const double k = kd - 6755399441055744.0;
  const double r = (xc - k * 0.693145751953125) - k * 1.42860682030941723212e-6;
  double p = 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const double scale = as_double((kbits + 1023u) << 52);
  const uint64_t keep = 0ull - static_cast<uint64_t>(x >= -708.0);
  return as_double(as_u64(p * scale) & keep);
}

template <int D>
void move_loglik_d(const double* __restrict rho, std::size_t stride, int row_begin, int row_end,
                   const double* u, const double* chi, double scale, std::size_t n,
                   bool accumulate, double* __restrict out) {
  double c[D];
  for (int j = 0; j < D; ++j) c[j] = chi[j];
  if (!accumulate)
    for (std::size_t i = 0; i < n; ++i) out[i] = 0.0;
  for (int a = row_begin; a < row_end; ++a) {
    const double* row = rho + static_cast<std::size_t>(a) * D * stride;
    const double ua = u[a];
    for (std::size_t i = 0; i < n; ++i) {
      double r = ua;
      for (int j = 0; j < D; ++j) r -= row[j * stride + i] * c[j];
      out[i] -= scale * r * r;
    }
  }
}

void move_loglik(const double* rho, std::size_t stride, int pose_dims, int row_begin,
                 int row_end, const double* u, const double* chi, double scale, std::size_t n,
                 bool accumulate, double* out) {
  if (pose_dims == 3)
    move_loglik_d<3>(rho, stride, row_begin, row_end, u, chi, scale, n, accumulate, out);
  else
    move_loglik_d<6>(rho, stride, row_begin, row_end, u, chi, scale, n, accumulate, out);
}

// Reductions keep 16 partial sums, one per lane, in two 8-wide vector accumulators (GCC vector
// extensions: AVX-512 registers here, pairs or quads of SSE registers in the generic build),
// added in a fixed order at the end. The compiler may not reorder a floating-point sum itself;
// this way the sums vectorize and give the same bits on every run. (No function takes or
// returns a vector: that would change the ABI between the builds.)
typedef double v8d __attribute__((vector_size(64)));
typedef uint64_t v8u __attribute__((vector_size(64)));
typedef float v8f __attribute__((vector_size(32)));
constexpr int kAcc = 16;

inline double sum_lanes(const v8d& lo, const v8d& hi, const double* tail) {
  double t[kAcc];
  __builtin_memcpy(t, &lo, 64);
  __builtin_memcpy(t + 8, &hi, 64);
  double s = 0.0;
  for (int l = 0; l < kAcc; ++l) s += t[l] + tail[l];
  return s;
}

#define IJPF_LOAD8(v, p) __builtin_memcpy(&(v), (p), 64)

// exp_nonpositive on eight lanes: the same operations, lane by lane, as the scalar one.
inline void exp_nonpositive8(const v8d& x, v8d* out) {
  const v8d lim = v8d{} - 708.0;
  const v8d xc = x < lim ? lim : x;
  const v8d kd = xc * 1.4426950408889634 + 6755399441055744.0;
  const v8u kbits = (v8u)kd;
  const v8d k = kd - 6755399441055744.0;
  const v8d r = (xc - k * 0.693145751953125) - k * 1.42860682030941723212e-6;
  v8d p = v8d{} + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const v8u sbits = (kbits + 1023u) << 52;
  const v8d ps = p * (v8d)sbits;
  const v8u keep = (v8u)ps & (v8u)(x >= lim);
  __builtin_memcpy(out, &keep, 64);
}

double exp_shifted(const double* __restrict logw, double shift, std::size_t n,
                   double* __restrict w, double* sum_sq) {
  for (std::size_t i = 0; i < n; ++i) w[i] = exp_nonpositive(logw[i] - shift);
  v8d a0 = {}, a1 = {}, q0 = {}, q1 = {};
  std::size_t i = 0;
  for (; i + kAcc <= n; i += kAcc) {
    v8d w0, w1;
    IJPF_LOAD8(w0, w + i);
    IJPF_LOAD8(w1, w + i + 8);
    a0 += w0;
    a1 += w1;
    q0 += w0 * w0;
    q1 += w1 * w1;
  }
  double t1[kAcc] = {}, t2[kAcc] = {};
  for (int l = 0; i < n; ++i, ++l) {
    t1[l] = w[i];
    t2[l] = w[i] * w[i];
  }
  if (sum_sq != nullptr) *sum_sq = sum_lanes(q0, q1, t2);
  return sum_lanes(a0, a1, t1);
}

// The weights w_i = exp(logw[i] + delta * l[i] - max) of a tempering stage, never stored:
// sums[0..3] = sum w, sum w^2, sum w l, sum w^2 l. Two read-only passes (the largest exponent,
// then the sums), eight particles at a time; the last n % 8 are padded with weight 0.
void tempered_sums(const double* __restrict logw, const double* __restrict l, double delta,
                   std::size_t n, double* sums) {
  const v8d ninf = v8d{} - __builtin_inf();
  auto load = [&](std::size_t i, v8d* t, v8d* li) {
    if (i + 8 <= n) {
      v8d a;
      IJPF_LOAD8(a, logw + i);
      IJPF_LOAD8(*li, l + i);
      *t = a + delta * *li;
    } else {
      *t = ninf;
      *li = v8d{};
      for (std::size_t k = 0; i + k < n; ++k) {
        (*li)[k] = l[i + k];
        (*t)[k] = logw[i + k] + delta * l[i + k];
      }
    }
  };
  v8d m0 = ninf;
  for (std::size_t i = 0; i < n; i += 8) {
    v8d t, li;
    load(i, &t, &li);
    m0 = m0 < t ? t : m0;
  }
  double mx = -__builtin_inf();
  for (int k = 0; k < 8; ++k) mx = mx < m0[k] ? m0[k] : mx;
  v8d s1 = {}, s2 = {}, s1l = {}, s2l = {};
  if (mx > -__builtin_inf()) {
    for (std::size_t i = 0; i < n; i += 8) {
      v8d t, li, w;
      load(i, &t, &li);
      exp_nonpositive8(t - mx, &w);
      const v8d w2 = w * w;
      s1 += w;
      s2 += w2;
      // 0 * l where w = 0 (l may be -inf there): the weight decides.
      const v8d wl = w * li, w2l = w2 * li;
      s1l += w > 0.0 ? wl : v8d{};
      s2l += w2 > 0.0 ? w2l : v8d{};
    }
  }
  for (int q = 0; q < 4; ++q) sums[q] = 0.0;
  for (int k = 0; k < 8; ++k) {
    sums[0] += s1[k];
    sums[1] += s2[k];
    sums[2] += s1l[k];
    sums[3] += s2l[k];
  }
}

void moments(const double* __restrict rho, std::size_t stride, int entries,
             const double* __restrict w, const double* centre, std::size_t n,
             double* s1, double* s2) {
  for (int e = 0; e < entries; ++e) {
    const double* x = rho + static_cast<std::size_t>(e) * stride;
    const double c = centre[e];
    v8d m0 = {}, m1 = {}, q0 = {}, q1 = {};
    std::size_t i = 0;
    for (; i + kAcc <= n; i += kAcc) {
      v8d x0, x1, w0, w1;
      IJPF_LOAD8(x0, x + i);
      IJPF_LOAD8(x1, x + i + 8);
      IJPF_LOAD8(w0, w + i);
      IJPF_LOAD8(w1, w + i + 8);
      const v8d d0 = x0 - c, d1 = x1 - c;
      const v8d wd0 = w0 * d0, wd1 = w1 * d1;
      m0 += wd0;
      m1 += wd1;
      q0 += wd0 * d0;
      q1 += wd1 * d1;
    }
    double t1[kAcc] = {}, t2[kAcc] = {};
    for (int l = 0; i < n; ++i, ++l) {
      const double d = x[i] - c;
      t1[l] = w[i] * d;
      t2[l] = w[i] * d * d;
    }
    s1[e] += sum_lanes(m0, m1, t1);
    s2[e] += sum_lanes(q0, q1, t2);
  }
}

void cross_moments(const double* __restrict rho, std::size_t stride, int dims,
                   const double* __restrict w, const double* centre, std::size_t n,
                   double* s) {
  for (int j = 0; j < dims; ++j) {
    const double* xj = rho + static_cast<std::size_t>(j) * stride;
    for (int k = j; k < dims; ++k) {
      const double* xk = rho + static_cast<std::size_t>(k) * stride;
      const double cj = centre[j], ck = centre[k];
      v8d a0 = {}, a1 = {};
      std::size_t i = 0;
      for (; i + kAcc <= n; i += kAcc) {
        v8d xj0, xj1, xk0, xk1, w0, w1;
        IJPF_LOAD8(xj0, xj + i);
        IJPF_LOAD8(xj1, xj + i + 8);
        IJPF_LOAD8(xk0, xk + i);
        IJPF_LOAD8(xk1, xk + i + 8);
        IJPF_LOAD8(w0, w + i);
        IJPF_LOAD8(w1, w + i + 8);
        a0 += w0 * (xj0 - cj) * (xk0 - ck);
        a1 += w1 * (xj1 - cj) * (xk1 - ck);
      }
      double t[kAcc] = {};
      for (int l = 0; i < n; ++i, ++l) t[l] = w[i] * (xj[i] - cj) * (xk[i] - ck);
      s[j * dims + k] += sum_lanes(a0, a1, t);
    }
  }
}


// Pass 1 of the resampler (resample.h): targets below each cdf value.
void count_targets_below(const double* __restrict cdf, std::size_t n, double inv_step,
                         std::size_t n_out, const double* __restrict uniforms, bool shared,
                         int32_t* __restrict below) {
  const double max_k = static_cast<double>(n_out);
  const double u0 = uniforms[0];
  for (std::size_t j = 0; j < n; ++j) {
    const double x = cdf[j] * inv_step;
    const double kf = __builtin_fmin(__builtin_floor(x), max_k);
    const int32_t k = static_cast<int32_t>(kf);
    // Target k itself (stratum k) when k < n_out; index n_out - 1 is a safe read otherwise.
    const int32_t ks = k < static_cast<int32_t>(n_out) ? k : static_cast<int32_t>(n_out) - 1;
    const double u = shared ? u0 : uniforms[ks];
    below[j] = k + static_cast<int32_t>(k < static_cast<int32_t>(n_out) && u < x - kf);
  }
}

void gather_jitter(const double* __restrict src, std::size_t src_stride, int entries,
                   const int32_t* __restrict idx, const float* __restrict z,
                   const double* scale, std::size_t n, double* __restrict dst,
                   std::size_t dst_stride) {
  for (int e = 0; e < entries; ++e) {
    const double* s = src + static_cast<std::size_t>(e) * src_stride;
    double* d = dst + static_cast<std::size_t>(e) * dst_stride;
    if (z == nullptr) {
      for (std::size_t i = 0; i < n; ++i) d[i] = s[idx[i]];
    } else {
      const float* ze = z + static_cast<std::size_t>(e) * n;
      const double k = scale[e];
      for (std::size_t i = 0; i < n; ++i) d[i] = s[idx[i]] + k * static_cast<double>(ze[i]);
    }
  }
}

// The row's log target up to a constant, -0.5 |U (x - mu)|^2 (U upper triangular, row-major),
// of eight particles.
template <int D>
inline void logtarget8(const v8d* x, const double* U, const double* mu, v8d* out) {
  v8d d[D];
  for (int j = 0; j < D; ++j) d[j] = x[j] - mu[j];
  v8d sq = {};
  for (int j = 0; j < D; ++j) {
    v8d y = {};
    for (int k = j; k < D; ++k) y += U[j * D + k] * d[k];
    sq += y * y;
  }
  *out = -0.5 * sq;
}

template <int D>
void row_logtarget_d(const double* __restrict rho, std::size_t stride, const double* U,
                     const double* mu, std::size_t n, double* __restrict out) {
  double Ul[D * D], ml[D];
  for (int j = 0; j < D * D; ++j) Ul[j] = U[j];
  for (int j = 0; j < D; ++j) ml[j] = mu[j];
  for (std::size_t i = 0; i < n; i += 8) {
    v8d x[D], t;
    if (i + 8 <= n) {
      for (int j = 0; j < D; ++j) IJPF_LOAD8(x[j], rho + j * stride + i);
    } else {
      for (int j = 0; j < D; ++j) {
        x[j] = v8d{};
        for (std::size_t l = 0; i + l < n; ++l) x[j][l] = rho[j * stride + i + l];
      }
    }
    logtarget8<D>(x, Ul, ml, &t);
    for (std::size_t l = 0; l < 8 && i + l < n; ++l) out[i + l] = t[l];
  }
}

void row_logtarget(const double* rho, std::size_t stride, int dims, const double* U,
                   const double* mu, std::size_t n, double* out) {
  if (dims == 3)
    row_logtarget_d<3>(rho, stride, U, mu, n, out);
  else
    row_logtarget_d<6>(rho, stride, U, mu, n, out);
}

// The forgetting's log weight ratio of one row: lw[i] += k * sum_j x_j (sum_l Q_jl x_l - b2_j),
// summed in that order. Eight particles at a time in vector registers, the tail by the same code
// on zero-padded lanes (their results are not stored).
template <int D>
void forget_reweight_d(const double* __restrict rho, std::size_t stride, const double* Q, const double* b2, double k,
                       std::size_t n, double* __restrict lw) {
  double Ql[D * D], bl[D];
  for (int j = 0; j < D * D; ++j) Ql[j] = Q[j];
  for (int j = 0; j < D; ++j) bl[j] = b2[j];
  for (std::size_t i = 0; i < n; i += 8) {
    v8d x[D], w;
    const bool full = i + 8 <= n;
    if (full) {
      for (int j = 0; j < D; ++j) IJPF_LOAD8(x[j], rho + j * stride + i);
      IJPF_LOAD8(w, lw + i);
    } else {
      w = v8d{};
      for (int j = 0; j < D; ++j) {
        x[j] = v8d{};
        for (std::size_t l = 0; i + l < n; ++l) x[j][l] = rho[j * stride + i + l];
      }
      for (std::size_t l = 0; i + l < n; ++l) w[l] = lw[i + l];
    }
    v8d q = {};
    for (int j = 0; j < D; ++j) {
      v8d qj = {};
      for (int l = 0; l < D; ++l) qj += Ql[j * D + l] * x[l];
      q += x[j] * (qj - bl[j]);
    }
    w += k * q;
    if (full) __builtin_memcpy(lw + i, &w, 64);
    else
      for (std::size_t l = 0; i + l < n; ++l) lw[i + l] = w[l];
  }
}

void forget_reweight(const double* rho, std::size_t stride, int dims, const double* Q, const double* b2, double k,
                     std::size_t n, double* lw) {
  if (dims == 3)
    forget_reweight_d<3>(rho, stride, Q, b2, k, n, lw);
  else
    forget_reweight_d<6>(rho, stride, Q, b2, k, n, lw);
}

// Eight particles at a time in vector registers (the vectorizer does not take the particle loop
// around the loops over D); the last n % 8 are done in a padded copy, by the same code.
template <int D>
std::size_t row_metropolis_d(double* __restrict rho, std::size_t stride, const double* Lc,
                             const float* __restrict z, const double* __restrict uni,
                             const double* U, const double* mu, std::size_t n,
                             double* __restrict lt) {
  double Ul[D * D], Ll[D * D], ml[D];
  for (int j = 0; j < D * D; ++j) { Ul[j] = U[j]; Ll[j] = Lc[j]; }
  for (int j = 0; j < D; ++j) ml[j] = mu[j];
  v8u accepted8 = {};
  // One group of eight: x[j] at xs + j * xstride, z[j] at zs + j * zstride, uniforms, targets.
  auto group = [&](double* xs, std::size_t xstride, const float* zs, std::size_t zstride,
                   const double* us, double* ls) {
    v8d x[D], zi[D], xp[D];
    for (int j = 0; j < D; ++j) {
      IJPF_LOAD8(x[j], xs + j * xstride);
      v8f zf;
      __builtin_memcpy(&zf, zs + j * zstride, 32);
      zi[j] = __builtin_convertvector(zf, v8d);
    }
    for (int j = 0; j < D; ++j) {
      v8d step = {};
      for (int k = 0; k <= j; ++k) step += Ll[j * D + k] * zi[k];
      xp[j] = x[j] + step;
    }
    v8d ltp;
    logtarget8<D>(xp, Ul, ml, &ltp);
    v8d lt0, u0;
    IJPF_LOAD8(lt0, ls);
    IJPF_LOAD8(u0, us);
    const v8d diff = ltp - lt0;
    v8d ratio;
    exp_nonpositive8(diff > 0.0 ? v8d{} : diff, &ratio);
    const v8u acc = (v8u)(u0 < ratio);
    for (int j = 0; j < D; ++j) {
      const v8u sel = ((v8u)xp[j] & acc) | ((v8u)x[j] & ~acc);
      __builtin_memcpy(xs + j * xstride, &sel, 64);
    }
    const v8u lsel = ((v8u)ltp & acc) | ((v8u)lt0 & ~acc);
    __builtin_memcpy(ls, &lsel, 64);
    accepted8 += acc & 1u;
  };
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) group(rho + i, stride, z + i, n, uni + i, lt + i);
  if (i < n) {
    // Padding lanes: x = 0, z = 0, target 0, uniform 1 (never accepted, as no ratio exceeds 1).
    const std::size_t t = n - i;
    double xs[D * 8] = {}, us[8], ls[8] = {};
    float zs[D * 8] = {};
    for (std::size_t l = 0; l < 8; ++l) us[l] = l < t ? uni[i + l] : 1.0;
    for (std::size_t l = 0; l < t; ++l) {
      ls[l] = lt[i + l];
      for (int j = 0; j < D; ++j) {
        xs[j * 8 + l] = rho[j * stride + i + l];
        zs[j * 8 + l] = z[j * n + i + l];
      }
    }
    group(xs, 8, zs, 8, us, ls);
    for (std::size_t l = 0; l < t; ++l) {
      lt[i + l] = ls[l];
      for (int j = 0; j < D; ++j) rho[j * stride + i + l] = xs[j * 8 + l];
    }
  }
  std::size_t accepted = 0;
  for (int l = 0; l < 8; ++l) accepted += accepted8[l];
  return accepted;
}

std::size_t row_metropolis(double* rho, std::size_t stride, int dims, const double* Lc,
                           const float* z, const double* uni, const double* U, const double* mu,
                           std::size_t n, double* lt) {
  if (dims == 3) return row_metropolis_d<3>(rho, stride, Lc, z, uni, U, mu, n, lt);
  return row_metropolis_d<6>(rho, stride, Lc, z, uni, U, mu, n, lt);
}

#undef IJPF_LOAD8

}  // namespace

extern const Kernels kKernels;
const Kernels kKernels = {
    IJPF_KERNEL_NAME, fill_normal,   fill_uniform,  move_loglik,         exp_shifted, tempered_sums,
    moments,          cross_moments, gather_jitter, count_targets_below, row_logtarget,
    row_metropolis,   forget_reweight,
};

}  // namespace ijpf::filter::detail::IJPF_KERNEL_NS
