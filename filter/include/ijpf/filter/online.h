// Estimators that go on learning from every control step after identification, and forget, so
// that a J^+ which drifts (a grasp that slips, a tension that changes) is tracked (issue 19).
// Each is an Estimator: update(u, chi_delta) takes an exploratory move or a control step alike.
//
// - KalmanJacobian: per actuator row a, u_a = j_a . chi + noise (sigma), j_a a random walk:
//   before each update its covariance grows by process_std^2 per entry (the exact posterior of a
//   drifting J^+ under that model) and is divided by `forgetting` (exponential forgetting, as
//   recursive least squares with a forgetting factor does). With process_std 0 and forgetting 1
//   it is the static exact posterior (LinearPosterior) in covariance form; with process_std 0 and
//   forgetting < 1 it is recursive least squares with forgetting started from the prior.
// - BroydenJacobian: the rank-one secant update of uncalibrated visual servoing,
//   J <- J + gain (u - J chi) chi^T / (chi . chi), from the prior's mean; a move too small to
//   carry information (|chi| below min_chi) is left out.
//
// Both update without allocating: every temporary is a member sized at construction.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/prior.h"

namespace ijpf::filter {

struct KalmanSettings {
  double sigma = 0.003;        // residual std of u, servo rad (equation 8's)
  double process_std = 0.0;    // per entry of J^+ and per update (rad per m); 0: none
  double forgetting = 1.0;     // in (0, 1]: the covariance is divided by it each update
  // The covariance is kept from shrinking below this per-entry variance floor after forgetting
  // (rad per m)^2 (0: none), so that a long run of uninformative steps cannot make it singular.
  double min_variance = 0.0;
};

class KalmanJacobian final : public Estimator {
 public:
  // Throws std::invalid_argument naming the setting (sigma > 0, process_std >= 0,
  // forgetting in (0, 1]) or the prior's fault.
  KalmanJacobian(const Prior& prior, const KalmanSettings& settings, const ConvergenceSettings& convergence = {});

  const Eigen::MatrixXd& estimate() const override { return mean_; }
  Eigen::MatrixXd spread() const override;
  std::string name() const override;
  const Eigen::MatrixXd& covariance(int a) const { return cov_[a]; }
  const KalmanSettings& settings() const { return settings_; }

 private:
  Status do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi, StepReport* report) override;
  bool do_restart(const Prior& belief) override;

  KalmanSettings settings_;
  Eigen::MatrixXd mean_, mean_next_;
  std::vector<Eigen::MatrixXd> cov_;
  std::vector<Eigen::MatrixXd> cov_next_;  // the update's result, swapped in when it is valid
  Eigen::VectorXd pchi_, gain_;            // scratch: P chi, the Kalman gain
};

struct BroydenSettings {
  double gain = 1.0;       // in (0, 2): 1 makes J chi = u exactly after the move
  double min_chi = 1e-5;   // m: shorter POM changes carry too little over the tracker's noise
};

class BroydenJacobian final : public Estimator {
 public:
  BroydenJacobian(const Prior& prior, const BroydenSettings& settings, const ConvergenceSettings& convergence = {});

  const Eigen::MatrixXd& estimate() const override { return jinv_; }
  // Broyden keeps no belief: the spread is the prior's, unchanged (NaN-free, for reports).
  Eigen::MatrixXd spread() const override { return prior_std_; }
  std::string name() const override;
  int skipped() const { return skipped_; }  // moves left out as too small

 private:
  Status do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi, StepReport* report) override;
  bool do_restart(const Prior& belief) override;

  BroydenSettings settings_;
  Eigen::MatrixXd jinv_, prior_std_;
  Eigen::VectorXd residual_;  // scratch
  int skipped_ = 0;
};

// When to re-identify (issue 19): the relative prediction error of the J^+ in use over the last
// `window` informative control steps, sqrt(sum ||J^+ chi - u||^2 / sum ||u||^2), as
// prediction_error() computes it over moves. A ratio of sums, not a mean of ratios: one step
// whose u is nearly zero cannot set it off. It fires when the window is full and the error is
// over `threshold`, then starts a fresh window, so that it needs `window` new steps to fire again.
// Tracker noise alone gives a floor that depends on how long the steps are against the noise
// (docs/scenarios.md has the twin's); the threshold sits above it.
// The defaults (docs/scenarios.md) were set on the twin's training seeds: at the shipped 0.05 mm
// spacing the window's error on paths whose grasp holds reached 0.79 at most, so 1.0 (the J^+
// predicts the steps no better than predicting no move at all) does not fire on noise.
struct TriggerSettings {
  double threshold = 1.0;  // relative
  int window = 36;         // control steps
};

class PredictionTrigger {
 public:
  // Throws std::invalid_argument naming the setting (threshold > 0, window >= 1).
  explicit PredictionTrigger(const TriggerSettings& settings);

  // One control step: the actuators' change u the encoders saw and the POM change chi, predicted
  // with `jinv` (the J^+ that chose the step). True when it fires. A step with a non-finite value
  // or a size that does not match is left out (false). Allocation-free.
  bool observe(const Eigen::MatrixXd& jinv, const Eigen::VectorXd& u, const Eigen::VectorXd& chi);
  // The current window's error; NaN until it holds `window` steps.
  double error() const;
  int steps() const { return count_; }  // in the current window
  double fired_error() const { return fired_; }  // the window's error when it last fired (NaN: never)
  void clear();
  const TriggerSettings& settings() const { return settings_; }

 private:
  TriggerSettings settings_;
  std::vector<double> residual2_, move2_;  // ring buffers
  int next_ = 0, count_ = 0;
  double fired_ = std::numeric_limits<double>::quiet_NaN();
};

// The last `window` control steps (u, chi) given to it, to ask how well a J^+ predicts them with
// the trigger's measure: a re-identified J^+ is kept only if it predicts the path's recent steps
// better than the J^+ in use (issue 19). Allocation-free after construction.
class StepWindow {
 public:
  // Throws std::invalid_argument for sizes under 1.
  StepWindow(int actuators, int pose_dims, int window);
  // False (the step left out) for a size that does not match or a value that is not finite.
  bool push(const Eigen::VectorXd& u, const Eigen::VectorXd& chi);
  int size() const { return count_; }
  // sqrt(sum ||J^+ chi - u||^2 / sum ||u||^2) over the steps held: NaN when none is held, no
  // actuator moved, or jinv is not actuators x pose_dims and finite.
  double relative_error(const Eigen::MatrixXd& jinv) const;

 private:
  Eigen::MatrixXd u_, chi_;  // one column a step
  int next_ = 0, count_ = 0;
};

}  // namespace ijpf::filter
