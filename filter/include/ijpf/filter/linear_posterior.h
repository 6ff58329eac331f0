// The exact posterior of J^+ for the particle filter's own model: the same independent Gaussian
// prior per entry and u = J^+ chi + noise, noise N(0, sigma^2) per actuator. Each actuator row is
// then a Bayesian linear regression on chi (a Kalman update per row, in information form). It is
// the best estimate the data allow under that model: a reference for the particle filter and an
// estimator of its own.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/prior.h"

namespace ijpf::filter {

class LinearPosterior final : public Estimator {
 public:
  LinearPosterior(const Prior& prior, double sigma, const ConvergenceSettings& convergence = {});

  const Eigen::MatrixXd& estimate() const override { return mean_; }
  Eigen::MatrixXd spread() const override;
  std::string name() const override { return "exact linear-Gaussian posterior"; }
  // Posterior covariance of row a (pose_dims x pose_dims).
  const Eigen::MatrixXd& covariance(int a) const { return cov_[a]; }

 private:
  Status do_update(const Eigen::VectorXd& u, const Eigen::VectorXd& chi,
                   StepReport* report) override;

  double inv_s2_;
  Eigen::MatrixXd prior_precision_;  // actuators x pose_dims: 1 / std^2
  Eigen::MatrixXd info_vector_;      // actuators x pose_dims: precision * mean, summed
  Eigen::MatrixXd data_precision_;   // pose_dims x pose_dims: sum chi chi^T / sigma^2
  Eigen::MatrixXd mean_;
  std::vector<Eigen::MatrixXd> cov_;
};

}  // namespace ijpf::filter
