// The inverse-Jacobian particle filter (paper, Algorithm 1 and equations 5 to 9).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/prior.h"
#include "ijpf/filter/resample.h"
#include "ijpf/filter/rng.h"

namespace ijpf::filter {

struct ParticleFilterSettings {
  enum class Weighting {
    // Default. Every particle is weighted by the likelihood of all moves so far, through the
    // linear model's sufficient statistics; each move is brought in by adaptive tempering that
    // keeps the effective sample size above ess_threshold * N, with resampling and Metropolis
    // moves that leave the posterior unchanged (resample-move SMC). Rows of J^+ are filtered
    // separately: under u = J^+ chi + noise with noise independent per actuator and the prior
    // independent per entry, they are independent a posteriori.
    kPosterior,
    // Algorithm 1 as the paper writes it: weights from the latest move only (equation 8),
    // stratified resampling of whole particles, roughening by the weighted standard deviation.
    kLatestMove,
  };
  enum class Kernel {
    kGaussian,        // w = exp(-||u - rho chi||^2 / (2 sigma^2)): a Gaussian radial basis function
    kEquation8Norm,   // w = exp(-||u - rho chi|| / (2 sigma^2)): equation 8 as printed (no square)
  };

  Weighting weighting = Weighting::kPosterior;
  int particles = 10000;
  // Std of each actuator's residual u - J^+ chi, rad (equation 8's sigma). It should match the
  // noise the tracker puts into chi (mapped through J^+): too small and one noisy move
  // overrules the rest, too large and identification takes more moves.
  double sigma = 0.002;
  Resampler resampler = Resampler::kStratified;
  ConvergenceSettings convergence;
  int threads = 1;

  // kLatestMove only. Measured on 100 synthetic systems (BENCHMARKS.md): roughening 0.5 beat
  // 0.1, 0.25 and 1.0; and this mode wants sigma 3 to 10 times the true residual noise, since a
  // well-matched sigma lets one move select a handful of particles and the cloud collapses.
  Kernel kernel = Kernel::kGaussian;
  double roughening = 0.5;  // jitter std as a multiple of each entry's weighted std

  // kPosterior only.
  double ess_threshold = 0.5;
  int metropolis_sweeps = 4;  // Metropolis sweeps after each resampling
  int max_stages = 64;        // tempering stages per move and row, at most
  // Learning on along a path (issue 19): before each move the past moves' sufficient statistics
  // are multiplied by this, so the target is the prior times the likelihood of moves k steps old
  // raised to forgetting^k (recursive least squares' exponential forgetting, with the prior kept
  // whole). The particles are reweighted from the old target to the forgotten one, then the move
  // is tempered in as before. 1: no forgetting (identification's full-history posterior).
  double forgetting = 1.0;
};

class ParticleFilter final : public Estimator {
 public:
  // Draws the initial particles from the prior (Algorithm 1, line 1). Throws
  // std::invalid_argument for settings out of range. The generator is owned; its seed decides
  // every draw, whatever the number of threads.
  ParticleFilter(const Prior& prior, const ParticleFilterSettings& settings, Rng rng);
  ~ParticleFilter() override;

  const Eigen::MatrixXd& estimate() const override { return estimate_; }
  Eigen::MatrixXd spread() const override { return spread_; }
  std::string name() const override;

  const ParticleFilterSettings& settings() const { return settings_; }
  int particles() const { return n_; }
  // Particle i (actuators x pose_dims), for tests and plots.
  Eigen::MatrixXd particle(int i) const;
  // Normalized weight of particle i in row a (kLatestMove: the same for every row).
  double weight(int row, int i) const;

 private:
  Status do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi,
                   StepReport* report) override;
  // kPosterior only: the particles drawn afresh from `belief`, the history forgotten; its draws
  // from a generator split off this one's.
  bool do_restart(const Prior& belief) override;
  Status update_latest_move(const double* u, const double* chi, StepReport* report);
  Status update_posterior(const double* u, const double* chi, StepReport* report);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  ParticleFilterSettings settings_;
  int n_;
  Rng rng_;
  Eigen::MatrixXd estimate_;
  Eigen::MatrixXd spread_;
};

}  // namespace ijpf::filter
