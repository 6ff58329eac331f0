#include "ijpf/filter/trials.h"

#include <algorithm>
#include <cmath>

#include "ijpf/filter/linear_posterior.h"

namespace ijpf::filter {

const char* to_string(EstimatorKind k) {
  switch (k) {
    case EstimatorKind::kPosteriorFilter: return "particle (posterior)";
    case EstimatorKind::kPaperFilter: return "particle (algorithm 1 as written)";
    case EstimatorKind::kExact: return "exact posterior";
  }
  return "?";
}

std::unique_ptr<Estimator> make_estimator(EstimatorKind kind, const Prior& prior,
                                          const SyntheticSystem& system,
                                          ParticleFilterSettings pf, uint64_t seed,
                                          double sigma_scale) {
  pf.sigma = system.residual_sigma * sigma_scale;
  if (kind == EstimatorKind::kExact)
    return std::make_unique<LinearPosterior>(prior, pf.sigma, pf.convergence);
  pf.weighting = kind == EstimatorKind::kPaperFilter
                     ? ParticleFilterSettings::Weighting::kLatestMove
                     : ParticleFilterSettings::Weighting::kPosterior;
  return std::make_unique<ParticleFilter>(prior, pf, Rng(seed, 7));
}

TrialResult run_trial(int index, const TrialSettings& t, EstimatorKind kind,
                      const ParticleFilterSettings& pf, double sigma_scale) {
  TrialResult r;
  r.pose_dims = 3 + 3 * (index % 2);
  const double condition = (index / 2) % 2 == 0 ? t.well_condition : t.bad_condition;
  // One generator for the system, prior and moves: the same trial index gives the same system
  // whichever estimator runs on it.
  Rng rng(t.seed, static_cast<uint64_t>(index));
  const SyntheticSystem system = make_synthetic_system(r.pose_dims, condition, t.noise_fraction, rng);
  r.condition = system.condition;
  const Prior prior = t.prior == TrialSettings::PriorKind::kNarrow
                          ? narrow_prior(system, t.narrow_relative, rng)
                          : broad_prior(system, rng);
  const std::vector<Move> moves = sample_moves(system, t.moves, rng);
  const std::vector<Move> held = sample_moves(system, t.held_out, rng);
  r.truth_error = prediction_error(system.jinv, held);

  auto est = make_estimator(kind, prior, system, pf, mix64(t.seed) ^ index, sigma_scale);
  r.held_out_error.push_back(prediction_error(est->estimate(), held));
  for (const Move& m : moves) {
    const StepReport rep = est->update(m);
    if (rep.status != Status::kOk) break;
    r.held_out_error.push_back(prediction_error(est->estimate(), held));
    if (rep.converged && r.converged_at < 0) r.converged_at = rep.iteration;
    if (t.stop_when_converged && rep.converged) break;
  }
  return r;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

}  // namespace ijpf::filter
