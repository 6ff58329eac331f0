#include "ijpf/filter/linear_posterior.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ijpf::filter {

LinearPosterior::LinearPosterior(const Prior& prior, double sigma,
                                 const ConvergenceSettings& convergence)
    : Estimator(prior.actuator_count(), prior.pose_dims(), convergence) {
  validate_prior(prior, "linear posterior prior");
  if (!(sigma > 0.0) || !std::isfinite(sigma))
    throw std::invalid_argument("sigma must be a finite number > 0; got " + std::to_string(sigma));
  inv_s2_ = 1.0 / (sigma * sigma);
  prior_precision_ = prior.std.array().square().inverse().matrix();
  info_vector_ = (prior_precision_.array() * prior.mean.array()).matrix();
  data_precision_ = Eigen::MatrixXd::Zero(pose_dims(), pose_dims());
  mean_ = prior.mean;
  for (int a = 0; a < actuators(); ++a)
    cov_.push_back(prior.std.row(a).array().square().matrix().asDiagonal());
}

Eigen::MatrixXd LinearPosterior::spread() const {
  Eigen::MatrixXd s(actuators(), pose_dims());
  for (int a = 0; a < actuators(); ++a) s.row(a) = cov_[a].diagonal().cwiseSqrt().transpose();
  return s;
}

// Row a: precision P_a = diag(1/s_a^2) + sum chi chi^T / sigma^2,
// mean_a = P_a^-1 (diag(1/s_a^2) m_a + sum chi u_a / sigma^2).
Status LinearPosterior::do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi,
                                  StepReport* report) {
  data_precision_ += chi * chi.transpose() * inv_s2_;
  for (int a = 0; a < actuators(); ++a) info_vector_.row(a) += chi.transpose() * (u[a] * inv_s2_);
  for (int a = 0; a < actuators(); ++a) {
    Eigen::MatrixXd P = data_precision_;
    P.diagonal() += prior_precision_.row(a).transpose();
    Eigen::LDLT<Eigen::MatrixXd> ldlt(P);
    if (ldlt.info() != Eigen::Success) return Status::kDegenerate;
    mean_.row(a) = ldlt.solve(info_vector_.row(a).transpose()).transpose();
    cov_[a] = ldlt.solve(Eigen::MatrixXd::Identity(pose_dims(), pose_dims()));
  }
  report->ess_fraction = 1.0;
  return Status::kOk;
}

}  // namespace ijpf::filter
