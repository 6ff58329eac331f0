// Seeded identification trials on synthetic systems: the statistical acceptance tests and
// `ijpf bench identify` share them.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/particle_filter.h"
#include "ijpf/filter/synthetic.h"

namespace ijpf::filter {

struct TrialSettings {
  enum class PriorKind { kNarrow, kBroad };
  PriorKind prior = PriorKind::kNarrow;
  double narrow_relative = 0.2;  // narrow prior std relative to |truth|
  double noise_fraction = 0.03;  // the truth's own relative prediction error
  // Systems cycle over pose dims {3, 6} x condition {well, badly}: trial t has pose_dims
  // 3 + 3 * (t % 2) and condition well_condition if (t / 2) % 2 == 0, else bad_condition.
  double well_condition = 3.0;
  double bad_condition = 30.0;
  int moves = 10;     // moves given to the estimator
  int held_out = 50;  // fresh moves to score predictions on
  bool stop_when_converged = false;
  uint64_t seed = 1;
};

enum class EstimatorKind { kPosteriorFilter, kPaperFilter, kExact };
const char* to_string(EstimatorKind k);

struct TrialResult {
  int pose_dims = 0;
  double condition = 0.0;
  // held_out_error[k]: relative prediction error on the held-out moves after k moves (k = 0:
  // the prior mean). Size moves + 1, or shorter when the estimator stopped at convergence.
  std::vector<double> held_out_error;
  int converged_at = -1;  // moves used when the convergence test first passed, -1 if never
  double truth_error = 0.0;  // the true J^+ on the same held-out moves: the noise floor
};

// Makes the estimator for a trial (pf settings apply to the particle filters; sigma is set from
// the system's residual noise unless sigma_scale says otherwise).
std::unique_ptr<Estimator> make_estimator(EstimatorKind kind, const Prior& prior,
                                          const SyntheticSystem& system,
                                          ParticleFilterSettings pf, uint64_t seed,
                                          double sigma_scale = 1.0);

TrialResult run_trial(int index, const TrialSettings& settings, EstimatorKind kind,
                      const ParticleFilterSettings& pf, double sigma_scale = 1.0);

// Quantile q in [0, 1] of values (linear interpolation); NaN-free input.
double quantile(std::vector<double> values, double q);

}  // namespace ijpf::filter
