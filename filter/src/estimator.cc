#include "ijpf/filter/estimator.h"

#include <cmath>
#include <limits>

#include "ijpf/filter/prior.h"

namespace ijpf::filter {

const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kBadInput: return "bad input (wrong size or not finite)";
    case Status::kDegenerate: return "degenerate weights (all zero or not finite)";
  }
  return "unknown";
}

Estimator::Estimator(int actuators, int pose_dims, const ConvergenceSettings& convergence)
    : actuators_(actuators), pose_dims_(pose_dims), convergence_(convergence) {}

bool Estimator::restart(const Prior& belief) {
  if (belief.mean.rows() != actuators_ || belief.mean.cols() != pose_dims_ || belief.std.rows() != actuators_ ||
      belief.std.cols() != pose_dims_ || !belief.mean.allFinite() || !belief.std.allFinite())
    return false;
  if (!do_restart(belief)) return false;
  streak_ = 0;
  converged_ = false;
  return true;
}

StepReport Estimator::update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi) {
  StepReport report;
  report.iteration = iterations_;
  report.converged = converged_;
  if (u.size() != actuators_ || chi.size() != pose_dims_ || !u.allFinite() || !chi.allFinite()) {
    report.status = Status::kBadInput;
    return report;
  }
  // Predict the move before using it.
  const Eigen::MatrixXd& before = estimate();
  double err2 = 0.0;
  for (int a = 0; a < actuators_; ++a) {
    const double r = before.row(a).dot(chi) - u[a];
    err2 += r * r;
  }
  const double unorm = u.norm();
  report.prediction_error =
      unorm > 0.0 ? std::sqrt(err2) / unorm : std::numeric_limits<double>::quiet_NaN();

  report.status = do_update(u, chi, &report);
  if (report.status != Status::kOk) return report;
  ++iterations_;
  report.iteration = iterations_;

  bool pass = false;
  if (convergence_.test == ConvergenceSettings::Test::kPrediction) {
    pass = std::isfinite(report.prediction_error) &&
           report.prediction_error < convergence_.epsilon;
  } else {
    pass = spread().norm() < convergence_.epsilon;
  }
  streak_ = pass ? streak_ + 1 : 0;
  converged_ = converged_ || streak_ >= convergence_.window;
  report.converged = converged_;
  return report;
}

double prediction_error(const Eigen::MatrixXd& jinv, const std::vector<Move>& moves) {
  double num = 0.0, den = 0.0;
  for (const Move& m : moves) {
    num += (jinv * m.chi_delta - m.u).squaredNorm();
    den += m.u.squaredNorm();
  }
  return den > 0.0 ? std::sqrt(num / den) : std::numeric_limits<double>::quiet_NaN();
}

std::vector<StepReport> run_moves(Estimator& estimator, const std::vector<Move>& moves,
                                  bool stop_when_converged) {
  std::vector<StepReport> reports;
  reports.reserve(moves.size());
  for (const Move& m : moves) {
    reports.push_back(estimator.update(m));
    if (stop_when_converged && estimator.converged()) break;
  }
  return reports;
}

}  // namespace ijpf::filter
