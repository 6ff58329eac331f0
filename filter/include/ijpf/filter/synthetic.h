// Synthetic hand-object systems with a known inverse Jacobian, for tests and `ijpf bench filter`:
// a linear map from actuator moves to POM changes with Model O-like scales (POM columns of about
// 10 mm per actuator rad, twin-notes.md), a chosen condition number and tracker noise.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/prior.h"
#include "ijpf/filter/rng.h"

namespace ijpf::filter {

struct SyntheticSystem {
  Eigen::MatrixXd jacobian;  // pose_dims x actuators: POM m (or rad) per actuator rad
  Eigen::MatrixXd jinv;      // actuators x pose_dims: the pseudoinverse, the truth to identify
  double explore_rad = 0.02; // each actuator moves uniformly in +-explore_rad
  Eigen::VectorXd noise_std; // pose_dims: tracker noise on chi_delta, m then rad
  // Std per actuator of the residual u - jinv * chi that the noise causes (rms over actuators):
  // the sigma a well-specified filter uses.
  double residual_sigma = 0.0;
  double condition = 1.0;    // condition number of the jacobian
};

// condition: ratio of the largest to the smallest singular value of the position block.
// noise_fraction: noise scaled so that the truth itself predicts moves with this relative error.
SyntheticSystem make_synthetic_system(int pose_dims, double condition, double noise_fraction,
                                      Rng& rng, int actuators = 3);

Move sample_move(const SyntheticSystem& system, Rng& rng);
std::vector<Move> sample_moves(const SyntheticSystem& system, int count, Rng& rng);

// Truth perturbed: std = relative * (|truth| + 0.1 rms(truth)), mean = truth + std * N(0, 1).
Prior narrow_prior(const SyntheticSystem& system, double relative, Rng& rng);
// As wide as a prior drawn over a hand's whole workspace: std = |truth| + 0.25 rms(truth) and
// mean = 0.25 truth + 0.25 std * N(0, 1), so the std is several times the mean and the truth lies
// about one std from it.
Prior broad_prior(const SyntheticSystem& system, Rng& rng);

}  // namespace ijpf::filter
