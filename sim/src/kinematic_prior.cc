#include "ijpf/sim/kinematic_prior.h"

#include <omp.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "ijpf/filter/rng.h"

namespace ijpf::sim {
namespace {

// One finger as a chain of two revolute joints in the palm frame.
struct Finger {
  int proximal = -1, distal = -1;        // joint indices
  Eigen::Isometry3d X_P_J1;              // proximal joint frame at q = 0, in the palm frame
  Eigen::Vector3d axis1, axis2;          // in their joint frames
  Eigen::Isometry3d X_J1_J2;             // distal joint frame in the proximal link frame
  Eigen::Vector3d pad;                   // pad centre in the distal link frame
  double r_p = 0, r_d = 0, r_s = 0;
  double lo1, hi1, lo2, hi2;
};

struct Kinematics {
  std::vector<Finger> fingers;
  Eigen::Isometry3d X_PC;  // camera in the palm frame
};

Kinematics build(const HandModel& hand) {
  if (hand.tendons.size() != 3) throw std::invalid_argument(hand.source + ": the prior needs three tendon fingers");
  std::vector<double> q0(hand.joints.size(), 0.0);
  for (int a : hand.abduction_joints) q0[a] = hand.abduction_hold;
  Kinematics k;
  for (const Tendon& t : hand.tendons) {
    if (t.pulleys.size() != 2)
      throw std::invalid_argument(hand.source + ": tendon '" + t.name + "' must pull two joints");
    Finger f;
    f.proximal = t.pulleys[0].joint;
    f.distal = t.pulleys[1].joint;
    const JointModel& j1 = hand.joints[f.proximal];
    const JointModel& j2 = hand.joints[f.distal];
    if (j2.parent_link != j1.child_link)
      throw std::invalid_argument(hand.source + ": tendon '" + t.name + "': distal joint not on the proximal link");
    f.X_P_J1 = hand.link_pose(j1.parent_link, q0) * j1.X_PJ;
    f.axis1 = j1.axis;
    f.axis2 = j2.axis;
    f.X_J1_J2 = j2.X_PJ;
    bool pad = false;
    for (const CollisionShape& s : hand.links[j2.child_link].shapes)
      if (s.kind == CollisionShape::Kind::kSphere) f.pad = s.X_LS.translation(), pad = true;
    if (!pad) throw std::invalid_argument(hand.source + ": finger '" + t.name + "' has no sphere pad");
    f.r_p = t.pulleys[0].moment_arm;
    f.r_d = t.pulleys[1].moment_arm;
    f.r_s = t.spool_radius;
    f.lo1 = j1.lower, f.hi1 = j1.upper, f.lo2 = j2.lower, f.hi2 = j2.upper;
    k.fingers.push_back(f);
  }
  if (hand.camera_link < 0) throw std::invalid_argument(hand.source + ": no camera link");
  k.X_PC = hand.link_pose(hand.camera_link, q0);
  return k;
}

// Fingertip position and its 3 x 2 Jacobian (palm frame) at joint angles (q1, q2).
void tip(const Finger& f, double q1, double q2, Eigen::Vector3d* p, Eigen::Matrix<double, 3, 2>* J) {
  const Eigen::Isometry3d X1 = f.X_P_J1 * Eigen::AngleAxisd(q1, f.axis1);
  const Eigen::Isometry3d X2 = X1 * f.X_J1_J2 * Eigen::AngleAxisd(q2, f.axis2);
  *p = X2 * f.pad;
  const Eigen::Vector3d w1 = X1.linear() * f.axis1, w2 = X2.linear() * f.axis2;
  J->col(0) = w1.cross(*p - X1.translation());
  J->col(1) = w2.cross(*p - X2.translation());
}

// The 6 x 3 Jacobian of one sample; false when singular.
bool jacobian(const Kinematics& k, const double* q, const Eigen::Vector3d& pom_P, Eigen::Matrix<double, 6, 3>* out) {
  Eigen::Vector3d p[3];
  Eigen::Matrix<double, 3, 2> Jt[3];
  for (int f = 0; f < 3; ++f) tip(k.fingers[f], q[2 * f], q[2 * f + 1], &p[f], &Jt[f]);
  // Rows 0-2: tendon lengths; rows 3-5: fingertip distances (0-1, 1-2, 2-0).
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  for (int f = 0; f < 3; ++f) {
    A(f, 2 * f) = k.fingers[f].r_p;
    A(f, 2 * f + 1) = k.fingers[f].r_d;
  }
  for (int e = 0; e < 3; ++e) {
    const int a = e, b = (e + 1) % 3;
    const Eigen::Vector3d d = p[a] - p[b];
    A.block<1, 2>(3 + e, 2 * a) = d.transpose() * Jt[a];
    A.block<1, 2>(3 + e, 2 * b) = -d.transpose() * Jt[b];
  }
  const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(A);
  if (!(std::abs(lu.determinant()) > 1e-18)) return false;
  // Rigid motion from the three fingertip velocities: v_f = v + w x (p_f - c).
  const Eigen::Vector3d c = (p[0] + p[1] + p[2]) / 3;
  Eigen::Matrix<double, 9, 6> M;
  for (int f = 0; f < 3; ++f) {
    const Eigen::Vector3d r = p[f] - c;
    M.block<3, 3>(3 * f, 0).setIdentity();
    Eigen::Matrix3d skew;
    skew << 0, r.z(), -r.y(), -r.z(), 0, r.x(), r.y(), -r.x(), 0;  // w x r = -r x w
    M.block<3, 3>(3 * f, 3) = skew;
  }
  const Eigen::Matrix<double, 6, 6> MtM = M.transpose() * M;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(MtM);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d R_CP = k.X_PC.linear().transpose();
  for (int a = 0; a < 3; ++a) {
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    b(a) = k.fingers[a].r_s;  // tendon a shortened by r_s per actuator rad
    const Eigen::Matrix<double, 6, 1> dq = lu.solve(b);
    Eigen::Matrix<double, 9, 1> v;
    for (int f = 0; f < 3; ++f) v.segment<3>(3 * f) = Jt[f] * dq.segment<2>(2 * f);
    const Eigen::Matrix<double, 6, 1> twist = ldlt.solve(M.transpose() * v);
    const Eigen::Vector3d w = twist.tail<3>();
    const Eigen::Vector3d v_pom = twist.head<3>() + w.cross(pom_P - c);
    out->block<3, 1>(0, a) = R_CP * v_pom;
    out->block<3, 1>(3, a) = R_CP * w;
  }
  return out->allFinite();
}

}  // namespace

bool kinematic_jacobian(const HandModel& hand, const std::vector<double>& q,
                        const Eigen::Vector3d& pom_C, Eigen::MatrixXd* J) {
  const Kinematics k = build(hand);
  double qq[6];
  for (int f = 0; f < 3; ++f) qq[2 * f] = q.at(k.fingers[f].proximal), qq[2 * f + 1] = q.at(k.fingers[f].distal);
  Eigen::Matrix<double, 6, 3> out;
  if (!jacobian(k, qq, k.X_PC * pom_C, &out)) return false;
  *J = out;
  return true;
}

filter::Prior make_kinematic_prior(const HandModel& hand, const PriorSettings& s, PriorReport* report,
                                   const std::function<void(std::int64_t, std::int64_t)>& progress) {
  if (s.samples < 2) throw std::invalid_argument("prior: samples must be >= 2");
  if (s.pose_dims != 3 && s.pose_dims != 6) throw std::invalid_argument("prior: pose_dims must be 3 or 6");
  if (!(s.min_depth > 0 && s.max_depth > s.min_depth)) throw std::invalid_argument("prior: need 0 < min_depth < max_depth");
  if (!(s.min_grip >= 0 && s.max_grip > s.min_grip)) throw std::invalid_argument("prior: need 0 <= min_grip < max_grip");
  if (!(s.max_condition > 1)) throw std::invalid_argument("prior: max_condition must be > 1");
  s.camera.validate();
  const Kinematics k = build(hand);
  const auto t0 = std::chrono::steady_clock::now();

  // Blocks of samples with their own random stream and accumulator: the result does not depend
  // on the number of threads.
  const std::int64_t block = 4096;
  const std::int64_t blocks = (s.samples + block - 1) / block;
  std::vector<filter::PriorAccumulator> acc(blocks, filter::PriorAccumulator(3, s.pose_dims));
  std::vector<std::int64_t> rejected(blocks, 0);
  std::int64_t done = 0;
  const int threads = s.threads > 0 ? s.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::int64_t b = 0; b < blocks; ++b) {
    filter::Rng rng(s.seed, static_cast<uint64_t>(b));
    const std::int64_t n = std::min(block, s.samples - b * block);
    for (std::int64_t i = 0; i < n;) {
      double q[6];
      for (int f = 0; f < 3; ++f) {
        const Finger& fg = k.fingers[f];
        q[2 * f] = fg.lo1 + (fg.hi1 - fg.lo1) * rng.uniform();
        q[2 * f + 1] = fg.lo2 + (fg.hi2 - fg.lo2) * rng.uniform();
      }
      // The POM: uniform over the image, depth uniform in the range.
      const double u = rng.uniform() * s.camera.width - 0.5, v = rng.uniform() * s.camera.height - 0.5;
      const double z = s.min_depth + (s.max_depth - s.min_depth) * rng.uniform();
      const Eigen::Vector3d pom_C((u - s.camera.cx) / s.camera.fx * z, (v - s.camera.cy) / s.camera.fy * z, z);
      // Fingertips that can hold one object.
      bool ok = true;
      Eigen::Vector3d p[3];
      Eigen::Matrix<double, 3, 2> Jt;
      for (int f = 0; f < 3; ++f) {
        tip(k.fingers[f], q[2 * f], q[2 * f + 1], &p[f], &Jt);
        ok = ok && p[f].z() > 0;
      }
      for (int e = 0; e < 3 && ok; ++e) {
        const double d = (p[e] - p[(e + 1) % 3]).norm();
        ok = d >= s.min_grip && d <= s.max_grip;
      }
      Eigen::Matrix<double, 6, 3> J;
      ok = ok && jacobian(k, q, k.X_PC * pom_C, &J);
      if (ok) {
        const Eigen::JacobiSVD<Eigen::Matrix3d> svd(J.topRows<3>());
        const Eigen::Vector3d sv = svd.singularValues();
        ok = sv(2) > 0 && sv(0) / sv(2) <= s.max_condition;
      }
      if (!ok) {
        ++rejected[b];
        continue;
      }
      if (s.pose_dims == 3) {
        acc[b].add(J.topRows<3>().inverse());
      } else {
        acc[b].add(J.completeOrthogonalDecomposition().pseudoInverse());
      }
      ++i;
    }
#pragma omp critical
    {
      done += n;
      if (progress && omp_get_thread_num() == 0) progress(done, s.samples);
    }
  }
  filter::PriorAccumulator total(3, s.pose_dims);
  PriorReport r;
  for (std::int64_t b = 0; b < blocks; ++b) {
    total.merge(acc[b]);
    r.rejected += rejected[b];
  }
  r.accepted = total.count();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (progress) progress(s.samples, s.samples);
  if (report) *report = r;
  filter::Prior prior;
  prior.mean = total.mean();
  prior.std = total.std();
  prior.hand = hand.source;
  prior.samples = total.count();
  for (const Tendon& t : hand.tendons) prior.actuators.push_back(t.actuator);
  prior.generator = "ijpf prior (kinematic model, section III-C), seed " + std::to_string(s.seed) +
                    ", depth " + std::to_string(s.min_depth) + " to " + std::to_string(s.max_depth) +
                    " m, grip " + std::to_string(s.min_grip) + " to " + std::to_string(s.max_grip) +
                    " m, condition <= " + std::to_string(s.max_condition);
  filter::validate_prior(prior, "generated prior");
  return prior;
}

}  // namespace ijpf::sim
