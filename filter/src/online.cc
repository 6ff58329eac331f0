#include "ijpf/filter/online.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ijpf::filter {
namespace {

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

KalmanJacobian::KalmanJacobian(const Prior& prior, const KalmanSettings& s, const ConvergenceSettings& convergence)
    : Estimator(prior.actuator_count(), prior.pose_dims(), convergence), settings_(s) {
  validate_prior(prior, "Kalman J^+ prior");
  if (!(s.sigma > 0) || !std::isfinite(s.sigma))
    throw std::invalid_argument("kalman sigma: must be a finite number > 0; got " + number(s.sigma));
  if (!(s.process_std >= 0) || !std::isfinite(s.process_std))
    throw std::invalid_argument("kalman process_std: must be a finite number >= 0; got " + number(s.process_std));
  if (!(s.forgetting > 0 && s.forgetting <= 1))
    throw std::invalid_argument("kalman forgetting: must be in (0, 1]; got " + number(s.forgetting));
  if (!(s.min_variance >= 0) || !std::isfinite(s.min_variance))
    throw std::invalid_argument("kalman min_variance: must be a finite number >= 0; got " + number(s.min_variance));
  mean_ = prior.mean;
  mean_next_ = prior.mean;
  for (int a = 0; a < actuators(); ++a) {
    cov_.push_back(prior.std.row(a).array().square().matrix().asDiagonal());
    cov_next_.push_back(cov_.back());
  }
  pchi_.resize(pose_dims());
  gain_.resize(pose_dims());
}

Eigen::MatrixXd KalmanJacobian::spread() const {
  Eigen::MatrixXd s(actuators(), pose_dims());
  for (int a = 0; a < actuators(); ++a) s.row(a) = cov_[a].diagonal().cwiseMax(0.0).cwiseSqrt().transpose();
  return s;
}

std::string KalmanJacobian::name() const {
  if (settings_.process_std == 0 && settings_.forgetting == 1) return "Kalman filter on J^+ (static)";
  if (settings_.process_std == 0) return "recursive least squares (forgetting " + number(settings_.forgetting) + ")";
  std::string n = "Kalman filter on J^+ (process noise " + number(settings_.process_std);
  if (settings_.forgetting < 1) n += ", forgetting " + number(settings_.forgetting);
  return n + ")";
}

// Row a, as a Kalman filter on the state j_a with the measurement u_a = chi . j_a + noise:
// predict P <- (P + q^2 I) / lambda, then K = P chi / (chi' P chi + sigma^2),
// j_a <- j_a + K (u_a - chi . j_a), P <- P - K (P chi)'.
Status KalmanJacobian::do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi, StepReport* report) {
  const double q2 = settings_.process_std * settings_.process_std;
  const double s2 = settings_.sigma * settings_.sigma;
  const int d = pose_dims();
  for (int a = 0; a < actuators(); ++a) {
    Eigen::MatrixXd& P = cov_next_[a];
    P = cov_[a];
    if (q2 > 0) P.diagonal().array() += q2;
    if (settings_.forgetting < 1) P /= settings_.forgetting;
    pchi_.noalias() = P * chi;
    const double innovation_var = chi.dot(pchi_) + s2;
    if (!(innovation_var > 0) || !std::isfinite(innovation_var)) return Status::kDegenerate;
    gain_ = pchi_ / innovation_var;
    const double r = u[a] - mean_.row(a).dot(chi);
    mean_next_.row(a) = mean_.row(a) + r * gain_.transpose();
    P.noalias() -= gain_ * pchi_.transpose();
    for (int i = 0; i < d; ++i) {  // keep it symmetric, and its variances at the floor
      for (int j = i + 1; j < d; ++j) P(i, j) = P(j, i) = 0.5 * (P(i, j) + P(j, i));
      if (P(i, i) < settings_.min_variance) P(i, i) = settings_.min_variance;
    }
    if (!P.allFinite() || !mean_next_.row(a).allFinite()) return Status::kDegenerate;
  }
  for (int a = 0; a < actuators(); ++a) std::swap(cov_[a], cov_next_[a]);
  std::swap(mean_, mean_next_);
  report->ess_fraction = 1.0;
  return Status::kOk;
}

bool KalmanJacobian::do_restart(const Prior& belief) {
  if ((belief.std.array() < 0).any()) return false;
  mean_ = belief.mean;
  for (int a = 0; a < actuators(); ++a) cov_[a] = belief.std.row(a).array().square().matrix().asDiagonal();
  return true;
}

BroydenJacobian::BroydenJacobian(const Prior& prior, const BroydenSettings& s, const ConvergenceSettings& convergence)
    : Estimator(prior.actuator_count(), prior.pose_dims(), convergence), settings_(s) {
  validate_prior(prior, "Broyden J^+ prior");
  if (!(s.gain > 0 && s.gain < 2)) throw std::invalid_argument("broyden gain: must be in (0, 2); got " + number(s.gain));
  if (!(s.min_chi >= 0) || !std::isfinite(s.min_chi))
    throw std::invalid_argument("broyden min_chi: must be a finite number >= 0; got " + number(s.min_chi));
  jinv_ = prior.mean;
  prior_std_ = prior.std;
  residual_.resize(actuators());
}

bool BroydenJacobian::do_restart(const Prior& belief) {
  jinv_ = belief.mean;
  prior_std_ = belief.std;
  return true;
}

std::string BroydenJacobian::name() const { return "Broyden update (gain " + number(settings_.gain) + ")"; }

Status BroydenJacobian::do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi, StepReport* report) {
  report->ess_fraction = 1.0;
  const double c2 = chi.squaredNorm();
  if (!(std::sqrt(c2) > settings_.min_chi)) {
    ++skipped_;
    return Status::kOk;
  }
  residual_ = u;
  residual_.noalias() -= jinv_ * chi;
  jinv_.noalias() += (settings_.gain / c2) * residual_ * chi.transpose();
  return Status::kOk;
}

namespace {
// ||J^+ chi - u||^2, row by row: no temporary. The trigger's and the step window's measure.
template <class U, class C>
double squared_residual(const Eigen::MatrixXd& jinv, const U& u, const C& chi) {
  double r2 = 0;
  for (Eigen::Index a = 0; a < u.size(); ++a) {
    const double r = jinv.row(a).dot(chi) - u[a];
    r2 += r * r;
  }
  return r2;
}
}  // namespace

PredictionTrigger::PredictionTrigger(const TriggerSettings& s) : settings_(s) {
  if (!(s.threshold > 0) || !std::isfinite(s.threshold))
    throw std::invalid_argument("trigger threshold: must be a finite number > 0; got " + number(s.threshold));
  if (s.window < 1) throw std::invalid_argument("trigger window: must be at least 1 step; got " + std::to_string(s.window));
  residual2_.assign(s.window, 0.0);
  move2_.assign(s.window, 0.0);
}

void PredictionTrigger::clear() {
  next_ = count_ = 0;
  std::fill(residual2_.begin(), residual2_.end(), 0.0);
  std::fill(move2_.begin(), move2_.end(), 0.0);
}

double PredictionTrigger::error() const {
  if (count_ < settings_.window) return std::numeric_limits<double>::quiet_NaN();
  double r = 0, m = 0;
  for (int k = 0; k < settings_.window; ++k) {
    r += residual2_[k];
    m += move2_[k];
  }
  return m > 0 ? std::sqrt(r / m) : std::numeric_limits<double>::quiet_NaN();
}

bool PredictionTrigger::observe(const Eigen::MatrixXd& jinv, const Eigen::VectorXd& u, const Eigen::VectorXd& chi) {
  if (jinv.rows() != u.size() || jinv.cols() != chi.size() || !u.allFinite() || !chi.allFinite() || !jinv.allFinite())
    return false;
  residual2_[next_] = squared_residual(jinv, u, chi);
  move2_[next_] = u.squaredNorm();
  next_ = (next_ + 1) % settings_.window;
  count_ = std::min(count_ + 1, settings_.window);
  const double e = error();
  if (!(e > settings_.threshold)) return false;
  fired_ = e;
  clear();
  return true;
}

StepWindow::StepWindow(int actuators, int pose_dims, int window) {
  if (actuators < 1 || pose_dims < 1 || window < 1)
    throw std::invalid_argument("step window: actuators, pose dims and window must each be at least 1; got " +
                                std::to_string(actuators) + ", " + std::to_string(pose_dims) + ", " + std::to_string(window));
  u_ = Eigen::MatrixXd::Zero(actuators, window);
  chi_ = Eigen::MatrixXd::Zero(pose_dims, window);
}

bool StepWindow::push(const Eigen::VectorXd& u, const Eigen::VectorXd& chi) {
  if (u.size() != u_.rows() || chi.size() != chi_.rows() || !u.allFinite() || !chi.allFinite()) return false;
  u_.col(next_) = u;
  chi_.col(next_) = chi;
  next_ = (next_ + 1) % static_cast<int>(u_.cols());
  count_ = std::min<int>(count_ + 1, static_cast<int>(u_.cols()));
  return true;
}

double StepWindow::relative_error(const Eigen::MatrixXd& jinv) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (jinv.rows() != u_.rows() || jinv.cols() != chi_.rows() || !jinv.allFinite()) return nan;
  double r2 = 0, m2 = 0;
  for (int k = 0; k < count_; ++k) {
    r2 += squared_residual(jinv, u_.col(k), chi_.col(k));
    m2 += u_.col(k).squaredNorm();
  }
  return m2 > 0 ? std::sqrt(r2 / m2) : nan;
}

}  // namespace ijpf::filter
