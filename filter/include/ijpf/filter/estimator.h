// One interface for every inverse-Jacobian estimator (the particle filter of Algorithm 1 and the
// exact linear-Gaussian posterior), driven one exploratory move at a time by the
// self-identification loop, or fed precalculated moves.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ijpf::filter {

struct Prior;  // prior.h

// One exploratory move: the actuator move and the POM change it caused.
struct Move {
  Eigen::VectorXd u;          // actuators; servo rad
  Eigen::VectorXd chi_delta;  // pose_dims; m (x, y, z), then rad (rotation vector) if 6
};

enum class Status {
  kOk,
  kBadInput,    // wrong size or a non-finite value: the move was not used, nothing changed
  kDegenerate,  // every weight was zero or not finite: the belief was left as it was
};
const char* to_string(Status s);

// What one update did. Filled without allocating.
struct StepReport {
  Status status = Status::kOk;
  int iteration = 0;  // moves used so far, this one included
  // Relative error ||J^+ chi - u|| / ||u|| of the estimate held before this move, on this move:
  // a prediction of a move the estimator had not seen. NaN when u = 0.
  double prediction_error = 0.0;
  bool converged = false;
  double ess_fraction = 1.0;  // effective sample size / N after the update (particle filters)
  int stages = 0;             // tempering stages (the posterior particle filter)
  double acceptance = 0.0;    // Metropolis acceptance rate over the update
};

// When identification may stop (the paper's equation 9 uses the particles' spread).
struct ConvergenceSettings {
  enum class Test {
    // Default. The estimate predicted each of the last `window` moves before seeing it within a
    // relative error of epsilon: it has shown that it predicts moves it was not given.
    kPrediction,
    // Equation 9 as written: the Frobenius norm of the element-wise standard deviation of the
    // belief stayed below epsilon (in the units of J^+) for `window` updates.
    kStdNorm,
  };
  Test test = Test::kPrediction;
  // 0.15: three fresh moves each predicted within 15% (the truth itself scores 3 to 5% under
  // typical tracker noise). Measured in BENCHMARKS.md: with 0.1 the filter needs about one move
  // more and 2 to 3 of 100 trials miss 8 moves; with 0.15 all converge within 8 and 98 of 100
  // then predict held-out moves within 10%.
  double epsilon = 0.15;
  int window = 3;
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  // Uses one move (Algorithm 1, lines 7 to 9, or the exact update). Never throws on bad values:
  // they come back as a status.
  StepReport update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi_delta);
  StepReport update(const Move& move) { return update(move.u, move.chi_delta); }

  // Current estimate of J^+ (actuators x pose_dims), Algorithm 1 line 11.
  virtual const Eigen::MatrixXd& estimate() const = 0;
  // Element-wise standard deviation of the belief (same shape as estimate()).
  virtual Eigen::MatrixXd spread() const = 0;
  virtual std::string name() const = 0;

  // Starts the belief again at `belief` (its mean and independent stds), keeping the settings,
  // and clears the convergence test: re-identification hands an online estimator what it found.
  // False, with nothing changed, for an estimator that cannot (the particle filters) or a belief
  // of the wrong shape.
  bool restart(const Prior& belief);

  int actuators() const { return actuators_; }
  int pose_dims() const { return pose_dims_; }
  int iterations() const { return iterations_; }
  bool converged() const { return converged_; }
  const ConvergenceSettings& convergence() const { return convergence_; }

 protected:
  Estimator(int actuators, int pose_dims, const ConvergenceSettings& convergence);

 private:
  // Restarts from a belief of the right shape; false where the estimator cannot.
  virtual bool do_restart(const Prior&) { return false; }
  // Uses a validated move; fills the estimator-specific fields of the report.
  virtual Status do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi_delta,
                           StepReport* report) = 0;

  int actuators_;
  int pose_dims_;
  ConvergenceSettings convergence_;
  int iterations_ = 0;
  int streak_ = 0;  // consecutive updates that passed the convergence test
  bool converged_ = false;
};

// Relative prediction error of J^+ over moves: sqrt(sum ||J^+ chi - u||^2 / sum ||u||^2).
double prediction_error(const Eigen::MatrixXd& jinv, const std::vector<Move>& moves);

// Feeds precalculated moves in order; stops after convergence when asked. One report per move used.
std::vector<StepReport> run_moves(Estimator& estimator, const std::vector<Move>& moves,
                                  bool stop_when_converged);

}  // namespace ijpf::filter
