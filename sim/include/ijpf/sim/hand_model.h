// The hand description read from URDF (urdfdom) plus ijpf's tendon extension: immutable once
// loaded (style: model apart from data). docs/hand-description.md documents the extension.
#pragma once

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

namespace ijpf::sim {

// A malformed hand description: one line naming the file, the element and what was expected.
class HandModelError : public std::runtime_error {
 public:
  explicit HandModelError(const std::string& message);  // made one line (filter/io.h, one_line)
};

struct CollisionShape {
  enum class Kind { kBox, kCylinder, kSphere };
  Kind kind = Kind::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full extents; cylinder: (r, r, length); sphere: (r, r, r); m
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();  // shape pose in the link frame
  std::string name;       // the URDF <collision name>, "" if none
  int convex_union = -1;  // the shapes of one <ijpf:convex_union> share an index >= 0: the twin
                          // simulates them as one convex shape (their union, checked convex)
};

// How far a point (link frame) is outside a shape, m; 0 inside or on it.
double distance_outside(const CollisionShape& s, const Eigen::Vector3d& p_L);

// How far the union of `shapes` is from convex, sampled: the largest distance outside every shape
// of a point on a segment between surface points of two different shapes, and that point (link
// frame). The surface points are a grid of each face, 9 x 9 on a box face, 32 around a cylinder;
// a union that is convex gives 0 (to round-off), and a dent narrower than the grid can pass.
struct ConvexityGap {
  double distance = 0.0;                              // m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // the worst point, link frame
};
ConvexityGap convexity_gap(const std::vector<CollisionShape>& shapes);

struct LinkModel {
  std::string name;
  double mass = 0.0;                                        // kg; 0 for a frame-only link
  Eigen::Isometry3d X_LI = Eigen::Isometry3d::Identity();   // inertial frame in the link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();        // kg m^2, in the inertial frame
  std::vector<CollisionShape> shapes;
  int parent_joint = -1;  // index into HandModel::joints; -1 for the root
};

struct JointModel {
  enum class Kind { kFixed, kRevolute };
  std::string name;
  Kind kind = Kind::kFixed;
  int parent_link = -1, child_link = -1;                    // indices into HandModel::links
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();   // joint (= child link) frame in the parent link frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();          // in the joint frame, unit
  double lower = 0.0, upper = 0.0;                          // rad
};

// One finger's tendon: T = stiffness * max(0, spool_radius * (theta - slack_angle)
//                                             - sum_i moment_arm_i * q_i), never negative.
// Joint torque tau_i = moment_arm_i * T - spring_stiffness_i * (q_i - rest_angle_i)
//                      - damping_i * dq_i.
struct Pulley {
  int joint = -1;                // index into HandModel::joints (revolute)
  double moment_arm = 0.0;       // m
  double spring_stiffness = 0.0; // N m / rad
  double rest_angle = 0.0;       // rad
  double damping = 0.0;          // N m s / rad
};
struct Tendon {
  std::string name;              // the finger
  std::string actuator;          // the servo that winds it
  double spool_radius = 0.0;     // m
  double stiffness = 0.0;        // N / m
  double slack_angle = 0.0;      // spool angle (rad) at which the tendon becomes taut, joints at 0
  std::vector<Pulley> pulleys;   // proximal first
};

struct HandModel {
  std::string source;            // the file it came from
  std::string name;
  std::vector<LinkModel> links;  // parents before children; links[0] is the root (the palm)
  std::vector<JointModel> joints;
  std::vector<Tendon> tendons;
  // Abduction: the swivel joints it drives (a joint and its mimics) and the angle it holds.
  std::string abduction_actuator;
  std::vector<int> abduction_joints;
  double abduction_hold = 0.0;   // rad
  int camera_link = -1;

  int link_index(const std::string& name) const;   // -1 if absent
  int joint_index(const std::string& name) const;  // -1 if absent
  // Pose of a link in the root frame with every revolute joint at its q (fixed joints as given;
  // abduction joints at q as well). q is indexed like joints.
  Eigen::Isometry3d link_pose(int link, const std::vector<double>& q) const;
};

// Reads the URDF with urdfdom and the ijpf:tendon and ijpf:abduction elements with TinyXML;
// checks that every tendon names revolute joints that exist, masses and sizes are positive, and
// at least one tendon is present. Throws HandModelError.
HandModel load_hand_model(const std::string& path);

}  // namespace ijpf::sim
