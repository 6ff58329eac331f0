#include "ijpf/filter/synthetic.h"

#include <Eigen/Dense>
#include <cmath>

namespace ijpf::filter {
namespace {

Eigen::MatrixXd gaussian_matrix(int rows, int cols, Rng& rng) {
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      // Box-Muller in double for the few scalar draws.
      const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
      m(i, j) = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
  return m;
}

Eigen::MatrixXd random_orthonormal(int rows, int cols, Rng& rng) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(gaussian_matrix(rows, cols, rng));
  return qr.householderQ() * Eigen::MatrixXd::Identity(rows, cols);
}

Eigen::MatrixXd pseudoinverse(const Eigen::MatrixXd& m) {
  return m.completeOrthogonalDecomposition().pseudoInverse();
}

}  // namespace

SyntheticSystem make_synthetic_system(int pose_dims, double condition, double noise_fraction,
                                      Rng& rng, int actuators) {
  SyntheticSystem s;
  const int A = actuators;
  // Position block: singular values 13 mm/rad down to 13/condition mm/rad, geometric.
  Eigen::VectorXd sv(A);
  for (int i = 0; i < A; ++i)
    sv[i] = 0.013 * std::pow(condition, -static_cast<double>(i) / std::max(1, A - 1));
  const Eigen::MatrixXd Jp =
      random_orthonormal(3, A, rng) * sv.asDiagonal() * random_orthonormal(A, A, rng).transpose();
  s.jacobian.resize(pose_dims, A);
  s.jacobian.topRows(3) = Jp;
  // Rotation block: about 0.3 rad of object rotation per actuator rad (an estimate).
  if (pose_dims == 6) s.jacobian.bottomRows(3) = 0.3 / std::sqrt(3.0) * gaussian_matrix(3, A, rng);
  s.jinv = pseudoinverse(s.jacobian);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(s.jacobian);
  s.condition = svd.singularValues()(0) / svd.singularValues()(A - 1);

  // Tracker noise, rotation noise 35 rad per m of position noise (0.2 degree per 0.1 mm),
  // scaled so that E||jinv n||^2 = noise_fraction^2 E||u||^2.
  Eigen::VectorXd shape = Eigen::VectorXd::Ones(pose_dims);
  if (pose_dims == 6) shape.tail(3).setConstant(35.0);
  const double u_rms2 = A * s.explore_rad * s.explore_rad / 3.0;
  const double gain2 = (s.jinv * shape.asDiagonal()).squaredNorm();
  const double scale = noise_fraction * std::sqrt(u_rms2 / gain2);
  s.noise_std = shape * scale;
  s.residual_sigma = std::sqrt((s.jinv * s.noise_std.asDiagonal()).squaredNorm() / A);
  return s;
}

Move sample_move(const SyntheticSystem& s, Rng& rng) {
  Move m;
  const int A = static_cast<int>(s.jacobian.cols()), D = static_cast<int>(s.jacobian.rows());
  m.u.resize(A);
  for (int a = 0; a < A; ++a) m.u[a] = s.explore_rad * (2.0 * rng.uniform() - 1.0);
  m.chi_delta = s.jacobian * m.u +
                (s.noise_std.array() * gaussian_matrix(D, 1, rng).col(0).array()).matrix();
  return m;
}

std::vector<Move> sample_moves(const SyntheticSystem& s, int count, Rng& rng) {
  std::vector<Move> moves;
  moves.reserve(count);
  for (int i = 0; i < count; ++i) moves.push_back(sample_move(s, rng));
  return moves;
}

namespace {
Prior make_prior(const SyntheticSystem& s, const Eigen::MatrixXd& mean, const Eigen::MatrixXd& sd) {
  Prior p;
  p.mean = mean;
  p.std = sd;
  p.hand = "synthetic";
  p.samples = 0;
  for (int a = 0; a < mean.rows(); ++a) p.actuators.push_back("actuator" + std::to_string(a));
  p.generator = "synthetic system, condition " + std::to_string(s.condition);
  return p;
}
}  // namespace

Prior narrow_prior(const SyntheticSystem& s, double relative, Rng& rng) {
  const Eigen::MatrixXd& T = s.jinv;
  const double rms = std::sqrt(T.squaredNorm() / T.size());
  const Eigen::MatrixXd sd = relative * (T.array().abs() + 0.1 * rms).matrix();
  const Eigen::MatrixXd z = gaussian_matrix(T.rows(), T.cols(), rng);
  return make_prior(s, T + (sd.array() * z.array()).matrix(), sd);
}

Prior broad_prior(const SyntheticSystem& s, Rng& rng) {
  const Eigen::MatrixXd& T = s.jinv;
  const double rms = std::sqrt(T.squaredNorm() / T.size());
  const Eigen::MatrixXd sd = (T.array().abs() + 0.25 * rms).matrix();
  const Eigen::MatrixXd z = gaussian_matrix(T.rows(), T.cols(), rng);
  return make_prior(s, 0.25 * T + 0.25 * (sd.array() * z.array()).matrix(), sd);
}

}  // namespace ijpf::filter
