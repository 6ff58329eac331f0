#include "ijpf/filter/particle_filter.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <sstream>
#include <stdexcept>

#include "kernels.h"

namespace ijpf::filter {

namespace {
// The posterior update's small matrices (pose dims, at most 6), on the stack: no allocation.
using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 6, 6>;
using SmallMatR = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, 6, 6>;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 6, 1>;
}  // namespace
namespace {

// Particles per block. Each block has its own random stream and its own partial sums, combined
// in block order, so results are the same for any number of threads.
constexpr int kBlock = 512;

template <class T>
struct AlignedArray {
  T* data = nullptr;
  std::size_t size = 0;
  explicit AlignedArray(std::size_t n = 0) { resize(n); }
  ~AlignedArray() { std::free(data); }
  AlignedArray(const AlignedArray&) = delete;
  AlignedArray& operator=(const AlignedArray&) = delete;
  void resize(std::size_t n) {
    std::free(data);
    size = n;
    data = nullptr;
    if (n == 0) return;
    const std::size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
    data = static_cast<T*>(std::aligned_alloc(64, bytes));
    if (data == nullptr) throw std::bad_alloc();
    std::fill(data, data + n, T{});
  }
  T& operator[](std::size_t i) { return data[i]; }
  const T& operator[](std::size_t i) const { return data[i]; }
};

}  // namespace

struct ParticleFilter::Impl {
  int A, D, E, N, nb, threads;
  std::size_t S;  // stride between entries
  const detail::Kernels& k = detail::kernels();

  AlignedArray<double> buf[2];
  std::vector<int> row_buf;  // which buffer holds row a
  AlignedArray<double> logw, ell, w, cdf, lt, uni;
  AlignedArray<int32_t> idx, below;
  AlignedArray<float> z;
  std::vector<double> block_w, block_w2, block_s1, block_s2, block_cross, block_max, block_scale;
  double sum_w2 = 0.0;
  std::vector<std::size_t> block_acc;
  std::vector<double> block_offset;  // resample_rows' scratch, nb

  Eigen::VectorXd prior_mean, prior_inv_std;  // E, row-major
  Eigen::VectorXd centre;                     // E: moments are taken about it
  Eigen::MatrixXd Q_prev;                     // D x D: sum chi chi^T / sigma^2 over past moves
  Eigen::MatrixXd b_prev;                     // D x A: column a = sum chi u_a / sigma^2
  std::vector<double> mh_scale;               // per row, adapted to the acceptance rate

  Impl(int actuators, int dims, int particles, int nthreads)
      : A(actuators), D(dims), E(actuators * dims), N(particles),
        nb((particles + kBlock - 1) / kBlock), threads(nthreads),
        S((static_cast<std::size_t>(particles) + 15) / 16 * 16) {
    buf[0].resize(E * S);
    buf[1].resize(E * S);
    row_buf.assign(A, 0);
    logw.resize(A * S);
    ell.resize(A * S);
    w.resize(S);
    cdf.resize(S);
    lt.resize(S);
    uni.resize(S);
    idx.resize(S);
    below.resize(S);
    z.resize(E * S);
    block_w.resize(nb);
    block_w2.resize(nb);
    block_s1.resize(nb * E);
    block_s2.resize(nb * E);
    block_cross.resize(nb * D * D);
    block_max.resize(nb);
    block_scale.resize(nb);
    block_acc.resize(nb);
    block_offset.resize(nb);
    mh_scale.assign(A, 2.38 / std::sqrt(static_cast<double>(D)));
  }

  double* row(int a) { return buf[row_buf[a]].data + static_cast<std::size_t>(a) * D * S; }
  double* other_row(int a) {
    return buf[1 - row_buf[a]].data + static_cast<std::size_t>(a) * D * S;
  }

  template <class F>
  void for_blocks(F&& f) {
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
    for (int b = 0; b < nb; ++b) {
      const std::size_t begin = static_cast<std::size_t>(b) * kBlock;
      const std::size_t end = std::min<std::size_t>(N, begin + kBlock);
      f(b, begin, end - begin);
    }
  }

  // Normalizing weights (Algorithm 1, line 8) in one pass over the particles, block by block:
  // produce(b, begin, n) writes the block's log weights, then w = exp(lw - block max) (the best
  // particle of each block has weight 1, so they cannot all underflow), the block's sums of w and
  // w^2, its local prefix sums (cdf), optionally the resampler's uniforms for its outputs (stream
  // (key, 2b)), and extra(b, begin, n) with these block-relative weights. Afterwards block b's
  // weights count block_scale[b] = exp(max_b - max) times: every sum over w taken per block must
  // be scaled by it. Returns the total weight, 0 when it is not usable.
  template <class Produce, class Extra>
  double weights_from(double* lw, bool draw_targets, uint64_t key, Resampler kind,
                      Produce&& produce, Extra&& extra) {
    for_blocks([&](int b, std::size_t begin, std::size_t n) {
      produce(b, begin, n);
      double m = -std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < n; ++i) m = std::max(m, lw[begin + i]);
      block_max[b] = m;
      if (std::isfinite(m)) {
        block_w[b] = k.exp_shifted(lw + begin, m, n, w.data + begin, &block_w2[b]);
      } else {
        std::fill(w.data + begin, w.data + begin + n, 0.0);
        block_w[b] = block_w2[b] = 0.0;
      }
      double s = 0.0;
      for (std::size_t i = 0; i < n; ++i) cdf[begin + i] = (s += w[begin + i]);
      if (draw_targets && kind == Resampler::kStratified) {
        Rng br(key, 2 * static_cast<uint64_t>(b));
        br.fill_uniform(uni.data + begin, n);
      }
      extra(b, begin, n);
    });
    if (draw_targets && kind == Resampler::kSystematic) uni[0] = Rng(key, 1).uniform();
    double mx = -std::numeric_limits<double>::infinity();
    for (double m : block_max) mx = std::max(mx, m);
    if (!std::isfinite(mx)) return 0.0;
    double total = 0.0, total2 = 0.0;
    for (int b = 0; b < nb; ++b) {
      block_scale[b] = std::isfinite(block_max[b]) ? std::exp(block_max[b] - mx) : 0.0;
      total += block_w[b] * block_scale[b];
      total2 += block_w2[b] * block_scale[b] * block_scale[b];
    }
    sum_w2 = total2;
    return std::isfinite(total) ? total : 0.0;
  }
  template <class Extra>
  double weights_from(double* lw, bool draw_targets, uint64_t key, Resampler kind,
                      Extra&& extra) {
    return weights_from(lw, draw_targets, key, kind, [](int, std::size_t, std::size_t) {},
                        extra);
  }
  double weights_from(double* lw) {
    return weights_from(lw, false, 0, Resampler::kStratified, [](int, std::size_t, std::size_t) {});
  }
  double ess_fraction(double total) const {
    return sum_w2 > 0.0 ? total * total / sum_w2 / N : 0.0;
  }

  // ESS / N of the weights exp(lw + delta * l) and its slope d log(ESS) / d log(delta), serial.
  struct Ess {
    double value, slope;
  };
  Ess ess_at(const double* lw, const double* l, double delta) {
    double s[4];
    k.tempered_sums(lw, l, delta, N, s);
    return {s[0] * s[0] / s[1] / N, delta * 2.0 * (s[2] / s[0] - s[3] / s[1])};
  }
  double ess_of(const double* lw, const double* l, double delta) {
    return ess_at(lw, l, delta).value;
  }

  // The largest delta in (0, rem) whose weights exp(lw + delta l) keep ESS >= tau, given that
  // delta = rem does not (at_rem). Safeguarded Newton on g(x) = log ESS(e^x) - log tau,
  // x = log delta in (log rem - 40, log rem), bisection where a step leaves the bracket; stops
  // when the bracket is under 0.01 (delta at most 1% short) or ESS(delta) is within 1% over tau.
  // Newton steps from the side where ESS < tau aim 0.005 short of the root, so that a root
  // approached from there is also bracketed. Stores ESS(delta) in *ess when it was evaluated.
  double tempering_step(const double* lw, const double* l, double rem, double tau, Ess at_rem,
                        double* ess) {
    const double log_tau = std::log(tau);
    double lo = std::log(rem) - 40.0, hi = std::log(rem);
    double x = hi, gx = std::log(at_rem.value) - log_tau, sx = at_rem.slope;
    for (int it = 0; it < 40 && hi - lo >= 0.01; ++it) {
      double next = std::numeric_limits<double>::quiet_NaN();
      if (std::isfinite(gx) && std::isfinite(sx) && sx < 0.0)
        next = x - gx / sx - (gx < 0.0 ? 0.005 : 0.0);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      const Ess e = ess_at(lw, l, std::exp(next));
      x = next;
      gx = std::log(e.value) - log_tau;
      sx = e.slope;
      if (e.value >= tau) {
        lo = next;
        *ess = e.value;
        if (gx <= 0.01) break;
      } else {
        hi = next;
      }
    }
    return std::exp(lo);
  }

  // Algorithm 1, line 9, after weights_from(..., draw_targets = true): resample rows [r0, r1)
  // into the other buffer, adding scale[e] * N(0, 1) to entry e when scale is not null (normals
  // from stream (key, 2b + 1)), and make it current.
  void resample_rows(int r0, int r1, double total, uint64_t key, Resampler kind,
                     const double* scale) {
    std::vector<double>& offset = block_offset;  // sized once: no allocation per resampling
    offset[0] = 0.0;
    for (int b = 1; b < nb; ++b) offset[b] = offset[b - 1] + block_w[b - 1] * block_scale[b - 1];
    for_blocks([&](int b, std::size_t begin, std::size_t n) {
      const double sc = block_scale[b];
      for (std::size_t i = 0; i < n; ++i) cdf[begin + i] = offset[b] + sc * cdf[begin + i];
      count_targets_below(kind, cdf.data, begin, begin + n, N, total, N, uni.data,
                          below.data);
    });
    for_blocks([&](int b, std::size_t begin, std::size_t n) {
      indices_from_counts(below.data, N, begin, begin + n, idx.data + begin);
      const float* zb = nullptr;
      if (scale != nullptr) {
        Rng br(key, 2 * static_cast<uint64_t>(b) + 1);
        float* zw = z.data + begin * E;
        br.fill_normal(zw, static_cast<std::size_t>(r1 - r0) * D * n);
        zb = zw;
      }
      for (int a = r0; a < r1; ++a)
        k.gather_jitter(row(a), S, D, idx.data + begin,
                        zb ? zb + static_cast<std::size_t>(a - r0) * D * n : nullptr,
                        scale ? scale + a * D : nullptr, n, other_row(a) + begin, S);
    });
    for (int a = r0; a < r1; ++a) row_buf[a] = 1 - row_buf[a];
  }

  // Inside a block pass, after w is set: weighted moments of rows [r0, r1) about centre.
  void accumulate_moments(int b, std::size_t begin, std::size_t n, int r0, int r1) {
    double* s1 = &block_s1[b * E];
    double* s2 = &block_s2[b * E];
    std::fill(s1 + r0 * D, s1 + r1 * D, 0.0);
    std::fill(s2 + r0 * D, s2 + r1 * D, 0.0);
    for (int a = r0; a < r1; ++a)
      k.moments(row(a) + begin, S, D, w.data + begin, centre.data() + a * D, n, s1 + a * D,
                s2 + a * D);
  }
  // Weighted mean and std of rows [r0, r1) from the block sums (combined in block order).
  void finish_mean_std(int r0, int r1, double total, Eigen::MatrixXd* mean,
                       Eigen::MatrixXd* stdev) {
    for (int a = r0; a < r1; ++a)
      for (int j = 0; j < D; ++j) {
        const int e = a * D + j;
        double s1 = 0.0, s2 = 0.0;
        for (int b = 0; b < nb; ++b) {
          s1 += block_scale[b] * block_s1[b * E + e];
          s2 += block_scale[b] * block_s2[b * E + e];
        }
        const double m1 = s1 / total;
        (*mean)(a, j) = centre[e] + m1;
        (*stdev)(a, j) = std::sqrt(std::max(0.0, s2 / total - m1 * m1));
      }
  }
};

ParticleFilter::ParticleFilter(const Prior& prior, const ParticleFilterSettings& settings, Rng rng)
    : Estimator(prior.actuator_count(), prior.pose_dims(), settings.convergence),
      settings_(settings), n_(settings.particles), rng_(rng) {
  validate_prior(prior, "particle filter prior");
  if (settings.particles < 2)
    throw std::invalid_argument("particles must be >= 2; got " + std::to_string(settings.particles));
  if (!(settings.sigma > 0.0) || !std::isfinite(settings.sigma))
    throw std::invalid_argument("sigma must be a finite number > 0; got " +
                                std::to_string(settings.sigma));
  if (settings.threads < 1)
    throw std::invalid_argument("threads must be >= 1; got " + std::to_string(settings.threads));
  if (!(settings.roughening >= 0.0))
    throw std::invalid_argument("roughening must be >= 0; got " +
                                std::to_string(settings.roughening));
  if (!(settings.ess_threshold > 0.0 && settings.ess_threshold < 1.0))
    throw std::invalid_argument("ess_threshold must lie in (0, 1); got " +
                                std::to_string(settings.ess_threshold));
  if (settings.metropolis_sweeps < 0 || settings.max_stages < 1)
    throw std::invalid_argument("metropolis_sweeps must be >= 0 and max_stages >= 1");
  if (settings.convergence.window < 1 || !(settings.convergence.epsilon > 0.0))
    throw std::invalid_argument("convergence needs window >= 1 and epsilon > 0");
  if (!(settings.forgetting > 0.0 && settings.forgetting <= 1.0))
    throw std::invalid_argument("forgetting must lie in (0, 1]; got " + std::to_string(settings.forgetting));
  if (settings.forgetting < 1.0 && settings.weighting != ParticleFilterSettings::Weighting::kPosterior)
    throw std::invalid_argument("forgetting needs the posterior weighting (Algorithm 1 as printed keeps no history to forget)");

  const int A = actuators(), D = pose_dims();
  impl_ = std::make_unique<Impl>(A, D, n_, settings.threads);
  Impl& m = *impl_;
  m.prior_mean.resize(m.E);
  m.prior_inv_std.resize(m.E);
  for (int a = 0; a < A; ++a)
    for (int j = 0; j < D; ++j) {
      m.prior_mean[a * D + j] = prior.mean(a, j);
      m.prior_inv_std[a * D + j] = 1.0 / prior.std(a, j);
    }
  m.centre = m.prior_mean;
  m.Q_prev = Eigen::MatrixXd::Zero(D, D);
  m.b_prev = Eigen::MatrixXd::Zero(D, A);
  estimate_ = prior.mean;
  spread_ = prior.std;

  // Algorithm 1, line 1: every entry drawn independently from its Gaussian.
  const uint64_t key = rng_.next_u64();
  m.for_blocks([&](int b, std::size_t begin, std::size_t n) {
    Rng br(key, static_cast<uint64_t>(b));
    float* zb = m.z.data + begin * m.E;
    br.fill_normal(zb, m.E * n);
    for (int e = 0; e < m.E; ++e) {
      double* x = m.buf[0].data + e * m.S + begin;
      const double mu = m.prior_mean[e], sd = 1.0 / m.prior_inv_std[e];
      for (std::size_t i = 0; i < n; ++i) x[i] = mu + sd * static_cast<double>(zb[e * n + i]);
    }
  });
}

ParticleFilter::~ParticleFilter() = default;

std::string ParticleFilter::name() const {
  if (settings_.weighting != ParticleFilterSettings::Weighting::kPosterior) return "particle (algorithm 1 as written)";
  if (settings_.forgetting == 1.0) return "particle (posterior)";
  std::ostringstream o;
  o << "particle (posterior, forgetting " << settings_.forgetting << ")";
  return o.str();
}

Eigen::MatrixXd ParticleFilter::particle(int i) const {
  Eigen::MatrixXd p(actuators(), pose_dims());
  for (int a = 0; a < actuators(); ++a)
    for (int j = 0; j < pose_dims(); ++j) p(a, j) = impl_->row(a)[j * impl_->S + i];
  return p;
}

double ParticleFilter::weight(int row, int i) const {
  Impl& m = *impl_;
  if (settings_.weighting == ParticleFilterSettings::Weighting::kLatestMove) return 1.0 / n_;
  const double* lw = m.logw.data + row * m.S;
  double mx = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < n_; ++j) mx = std::max(mx, lw[j]);
  double sum = 0.0;
  for (int j = 0; j < n_; ++j) sum += std::exp(lw[j] - mx);
  return std::exp(lw[i] - mx) / sum;
}

Status ParticleFilter::do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi,
                                 StepReport* report) {
  if (settings_.weighting == ParticleFilterSettings::Weighting::kLatestMove)
    return update_latest_move(u.data(), chi.data(), report);
  return update_posterior(u.data(), chi.data(), report);
}

// Algorithm 1, lines 7 to 9, as written.
Status ParticleFilter::update_latest_move(const double* u, const double* chi, StepReport* report) {
  Impl& m = *impl_;
  const int A = m.A, D = m.D;
  const double sigma2 = settings_.sigma * settings_.sigma;
  const bool gaussian = settings_.kernel == ParticleFilterSettings::Kernel::kGaussian;
  double* lw = m.logw.data;

  // Lines 7 and 8 in one pass per block: predicted moves, log weights (equation 8), normalized
  // weights, and the weighted moments: the mean is the estimate (line 11), the std the
  // roughening scale and equation 9's spread.
  const uint64_t key = rng_.next_u64();
  const double total = m.weights_from(
      lw, true, key, settings_.resampler,
      [&](int, std::size_t begin, std::size_t n) {
        for (int a = 0; a < A; ++a)
          m.k.move_loglik(m.row(a) + begin, m.S, D, 0, 1, u + a, chi,
                          gaussian ? 0.5 / sigma2 : 1.0, n, a > 0, lw + begin);
        if (!gaussian)
          for (std::size_t i = 0; i < n; ++i)
            lw[begin + i] = -std::sqrt(-lw[begin + i]) / (2 * sigma2);
      },
      [&](int b, std::size_t begin, std::size_t n) { m.accumulate_moments(b, begin, n, 0, A); });
  if (!(total > 0.0)) return Status::kDegenerate;
  report->ess_fraction = m.ess_fraction(total);
  m.finish_mean_std(0, A, total, &estimate_, &spread_);
  for (int a = 0; a < A; ++a)
    for (int j = 0; j < D; ++j) m.centre[a * D + j] = estimate_(a, j);

  // Line 9: stratified resampling, then roughening along each parameter axis.
  Eigen::VectorXd scale(m.E);
  for (int a = 0; a < A; ++a)
    for (int j = 0; j < D; ++j) scale[a * D + j] = settings_.roughening * spread_(a, j);
  m.resample_rows(0, A, total, key, settings_.resampler, scale.data());
  return Status::kOk;
}

bool ParticleFilter::do_restart(const Prior& belief) {
  if (settings_.weighting != ParticleFilterSettings::Weighting::kPosterior) return false;
  for (int a = 0; a < belief.std.rows(); ++a)
    for (int j = 0; j < belief.std.cols(); ++j)
      if (!(belief.std(a, j) > 0)) return false;
  ParticleFilter fresh(belief, settings_, Rng(rng_.next_u64(), 0x72657374617274ULL));  // "restart"
  impl_ = std::move(fresh.impl_);
  rng_ = fresh.rng_;
  estimate_ = fresh.estimate_;
  spread_ = fresh.spread_;
  return true;
}

// Resample-move SMC on the full-history posterior, one row of J^+ at a time.
Status ParticleFilter::update_posterior(const double* u, const double* chi, StepReport* report) {
  Impl& m = *impl_;
  const int A = m.A, D = m.D, N = m.N;
  const double inv_s2 = 1.0 / (settings_.sigma * settings_.sigma);
  const double tau = settings_.ess_threshold;
  Eigen::Map<const Eigen::VectorXd> c(chi, D);
  SmallMat Qm(D, D);
  Qm.noalias() = c * c.transpose();  // an outer product into Qm: no temporary
  Qm *= inv_s2;

  int stages_total = 0;
  std::size_t accepted = 0, proposed = 0;
  double ess_min = 1.0;

  // Forgetting: each row's particles carry the old target, prior x exp(-(x'Qx - 2 b.x) / 2) with
  // the past statistics Q, b; the forgotten target has lambda Q, lambda b. The log ratio,
  // (1 - lambda) (x'Qx - 2 b.x) / 2, joins their log weights; then the statistics are scaled.
  // (Resampling and Metropolis moves below target the forgotten statistics.)
  const double lambda = settings_.forgetting;
  if (lambda < 1.0 && m.Q_prev.cwiseAbs().maxCoeff() > 0.0) {
    const double k = 0.5 * (1.0 - lambda);
    // Per particle i: q = sum_j x_j (sum_l Q_jl x_l - 2 b_j), in the vector kernels (the loop
    // here, vectorized by the compiler for SSE2 only, was a quarter of an update at 3 x 6).
    double Qr[36], b2[6];
    for (int j = 0; j < D; ++j)
      for (int l = 0; l < D; ++l) Qr[j * D + l] = m.Q_prev(j, l);
    for (int a = 0; a < A; ++a) {
      for (int j = 0; j < D; ++j) b2[j] = 2.0 * m.b_prev(j, a);
      m.k.forget_reweight(m.row(a), m.S, D, Qr, b2, k, static_cast<std::size_t>(N), m.logw.data + a * m.S);
    }
    m.Q_prev *= lambda;
    m.b_prev *= lambda;
  }

  for (int a = 0; a < A; ++a) {
    double* lw = m.logw.data + a * m.S;
    double* la = m.ell.data + a * m.S;
    const SmallVec bm = c * (u[a] * inv_s2);
    auto move_loglik = [&] {
      m.for_blocks([&](int, std::size_t begin, std::size_t n) {
        m.k.move_loglik(m.row(a) + begin, m.S, D, 0, 1, u + a, chi, 0.5 * inv_s2, n, false,
                        la + begin);
      });
    };

    // Resample row a, then Metropolis sweeps on the target prior x past moves x this move^phi.
    // False when the target is not a usable Gaussian (not finite).
    auto resample_move = [&](double phi) -> bool {
      // Weighted mean and covariance of the row: the proposal's shape.
      const uint64_t key = rng_.next_u64();
      const double total = m.weights_from(
          lw, true, key, settings_.resampler, [&](int b, std::size_t begin, std::size_t n) {
            double* cross = &m.block_cross[b * D * D];
            std::fill(cross, cross + D * D, 0.0);
            m.k.cross_moments(m.row(a) + begin, m.S, D, m.w.data + begin,
                              m.centre.data() + a * D, n, cross);
            m.accumulate_moments(b, begin, n, a, a + 1);
          });
      SmallVec mean1 = SmallVec::Zero(D);
      SmallMat cov = SmallMat::Zero(D, D);
      for (int b = 0; b < m.nb; ++b) {
        const double sc = m.block_scale[b];
        for (int j = 0; j < D; ++j) mean1[j] += sc * m.block_s1[b * m.E + a * D + j];
        for (int j = 0; j < D; ++j)
          for (int kk = j; kk < D; ++kk)
            cov(j, kk) += sc * m.block_cross[b * D * D + j * D + kk];
      }
      mean1 /= total;
      cov /= total;
      for (int j = 0; j < D; ++j)
        for (int kk = j; kk < D; ++kk) {
          cov(j, kk) -= mean1[j] * mean1[kk];
          cov(kk, j) = cov(j, kk);
        }
      // A floor keeps the proposal alive if the cloud has collapsed in some direction.
      for (int j = 0; j < D; ++j)
        cov(j, j) += 1e-12 * cov.diagonal().maxCoeff() + 1e-300;

      m.resample_rows(a, a + 1, total, key, settings_.resampler, nullptr);
      std::fill(lw, lw + N, 0.0);

      // Target: prior x exp(-(q0 - 2 b.x + x'Qx) / 2) with this move's statistics times phi, a
      // Gaussian: precision P = Q + diag(1 / prior std^2), mean P^-1 (b + prior mean / prior
      // std^2). The kernels take it as -|U (x - mu)|^2 / 2, U the upper Cholesky factor of P.
      const double* pm = m.prior_mean.data() + a * D;
      const double* pis = m.prior_inv_std.data() + a * D;
      SmallMat P = m.Q_prev + phi * Qm;
      SmallVec h = m.b_prev.col(a) + phi * bm;
      for (int j = 0; j < D; ++j) {
        P(j, j) += pis[j] * pis[j];
        h[j] += pm[j] * pis[j] * pis[j];
      }
      Eigen::LLT<SmallMat> target(P);
      if (target.info() != Eigen::Success) return false;
      const SmallVec mu = target.solve(h);
      const SmallMatR U =
          target.matrixU();
      if (!mu.allFinite() || !U.allFinite()) return false;
      m.for_blocks([&](int, std::size_t begin, std::size_t n) {
        m.k.row_logtarget(m.row(a) + begin, m.S, D, U.data(), mu.data(), n, m.lt.data + begin);
      });
      Eigen::LLT<SmallMat> llt(cov);
      const SmallMat chol = llt.info() == Eigen::Success ? SmallMat(llt.matrixL())
                                                         : SmallMat(cov.diagonal().cwiseSqrt().asDiagonal());
      for (int sweep = 0; sweep < settings_.metropolis_sweeps; ++sweep) {
        // Row-major lower-triangular step matrix for the kernel.
        const SmallMatR Lr = chol * m.mh_scale[a];
        const uint64_t skey = rng_.next_u64();
        m.for_blocks([&](int b, std::size_t begin, std::size_t n) {
          Rng br(skey, static_cast<uint64_t>(b));
          float* zb = m.z.data + begin * m.E;
          br.fill_normal(zb, D * n);
          br.fill_uniform(m.uni.data + begin, n);
          m.block_acc[b] = m.k.row_metropolis(m.row(a) + begin, m.S, D, Lr.data(), zb,
                                              m.uni.data + begin, U.data(), mu.data(), n,
                                              m.lt.data + begin);
        });
        std::size_t acc = 0;
        for (std::size_t x : m.block_acc) acc += x;
        accepted += acc;
        proposed += static_cast<std::size_t>(N);
        // Keep the acceptance rate near the 0.234 to 0.44 band of optimal random walks.
        const double rate = static_cast<double>(acc) / N;
        if (rate < 0.15) m.mh_scale[a] *= 0.7;
        else if (rate > 0.45) m.mh_scale[a] *= 1.3;
      }
      move_loglik();
      return true;
    };

    move_loglik();
    double phi = 0.0;
    int stages = 0;
    // lw all zero (just resampled): its ESS is exactly 1. last_ess: the ESS of lw, when known.
    bool flat = false;
    double last_ess = std::numeric_limits<double>::quiet_NaN();
    while (phi < 1.0) {
      const double rem = 1.0 - phi;
      double delta = rem;
      double ess_after = std::numeric_limits<double>::quiet_NaN();
      if (stages + 1 < settings_.max_stages) {
        const Impl::Ess ess_rem = m.ess_at(lw, la, rem);
        if (ess_rem.value >= tau) {
          ess_after = ess_rem.value;
        } else {
          if (!flat && m.ess_of(lw, la, 0.0) < tau) {
            // weights already poor: refresh before tempering on
            if (!resample_move(phi)) return Status::kDegenerate;
            flat = true;
            ++stages;
            continue;
          }
          delta = m.tempering_step(lw, la, rem, tau, ess_rem, &ess_after);
        }
      }  // else out of stages: take the rest of the move at once
      for (int i = 0; i < N; ++i) lw[i] += delta * la[i];
      flat = false;
      phi = delta >= rem ? 1.0 : phi + delta;
      ++stages;
      const double ess = std::isnan(ess_after) ? m.ess_of(lw, la, 0.0) : ess_after;
      if (!std::isfinite(ess)) return Status::kDegenerate;
      last_ess = ess;
      if (phi < 1.0 || ess < tau) {
        if (!resample_move(phi)) return Status::kDegenerate;
        flat = true;
      }
    }
    stages_total += stages;
    ess_min = std::min(ess_min, flat ? 1.0 : last_ess);
  }
  // The move joins the history.
  m.Q_prev += Qm;
  for (int a = 0; a < A; ++a) {
    m.b_prev.col(a) += c * (u[a] * inv_s2);
  }

  // Estimate: each row's weighted mean.
  for (int a = 0; a < A; ++a) {
    const double total =
        m.weights_from(m.logw.data + a * m.S, false, 0, settings_.resampler,
                       [&](int b, std::size_t begin, std::size_t n) {
                         m.accumulate_moments(b, begin, n, a, a + 1);
                       });
    if (!(total > 0.0)) return Status::kDegenerate;
    m.finish_mean_std(a, a + 1, total, &estimate_, &spread_);
  }
  for (int a = 0; a < A; ++a)
    for (int j = 0; j < D; ++j) m.centre[a * D + j] = estimate_(a, j);
  report->ess_fraction = ess_min;
  report->stages = stages_total;
  report->acceptance = proposed > 0 ? static_cast<double>(accepted) / proposed : 0.0;
  return Status::kOk;
}

}  // namespace ijpf::filter
