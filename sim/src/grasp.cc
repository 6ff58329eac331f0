#include "ijpf/sim/grasp.h"

#include <algorithm>
#include <cmath>

namespace ijpf::sim {
namespace {

// Extent of a shape along the object's z (half height), for placement.
double half_height_z(const CollisionShape& s) {
  const Eigen::Matrix3d& R = s.X_LS.linear();
  switch (s.kind) {
    case CollisionShape::Kind::kBox: {
      const Eigen::Vector3d h = s.size / 2;
      return std::abs(R(2, 0)) * h.x() + std::abs(R(2, 1)) * h.y() + std::abs(R(2, 2)) * h.z();
    }
    case CollisionShape::Kind::kCylinder: {
      const double c = std::abs(R(2, 2));
      return c * s.size.z() / 2 + s.size.x() * std::sqrt(std::max(0.0, 1 - c * c));
    }
    case CollisionShape::Kind::kSphere: return s.size.x();
  }
  return 0.0;
}

}  // namespace

double straight_pad_height(const HandModel& model) {
  std::vector<double> q(model.joints.size(), 0.0);
  for (int a : model.abduction_joints) q[a] = model.abduction_hold;
  double h = 0.0;
  for (const Tendon& t : model.tendons) {
    const int tip = model.joints[t.pulleys.back().joint].child_link;
    for (const CollisionShape& s : model.links[tip].shapes)
      if (s.kind == CollisionShape::Kind::kSphere)
        h = std::max(h, (model.link_pose(tip, q) * s.X_LS).translation().z());
  }
  return h;
}

Placement default_placement(const ObjectModel& object) {
  double top = -1e9, bottom = 1e9;
  for (const CollisionShape& s : object.link.shapes) {
    const double z = s.X_LS.translation().z(), h = half_height_z(s);
    top = std::max(top, z + h);
    bottom = std::min(bottom, z - h);
  }
  Placement p;
  p.contact_height = std::isnan(object.grasp_contact_height) ? top - 0.25 * (top - bottom)
                                                             : object.grasp_contact_height;
  p.xy = object.grasp_xy;
  p.yaw = object.grasp_yaw;
  return p;
}

GraspResult establish_grasp(HandWorld& world, const ObjectModel& object, const Placement& place,
                            const GraspSettings& s) {
  const HandModel& model = world.model();
  GraspResult r;
  Eigen::Isometry3d X_PO = Eigen::Isometry3d::Identity();
  X_PO.linear() = Eigen::AngleAxisd(place.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_PO.translation() = Eigen::Vector3d(place.xy.x(), place.xy.y(),
                                       straight_pad_height(model) - place.contact_height);
  world.add_object(object, X_PO, true);

  // Close every finger at the same rate; each stops where its tendon reaches the tension.
  const int nt = static_cast<int>(model.tendons.size());
  std::vector<double> goal(nt, 0.0);
  std::vector<bool> done(nt, false);
  const double dt = world.time_step();
  const int max_steps = static_cast<int>(s.max_close_s / dt);
  for (int k = 0; k < max_steps && std::count(done.begin(), done.end(), false) > 0; ++k) {
    for (int t = 0; t < nt; ++t) {
      if (done[t]) continue;
      if (world.tendon_tension(t) >= s.holding_tension) {
        done[t] = true;
        goal[t] = world.servo_angle(t);
      } else {
        goal[t] += s.close_rate * dt;
      }
      world.set_servo_goal(t, goal[t]);
    }
    world.step();
  }
  r.servo_goals = goal;
  for (int t = 0; t < nt; ++t)
    if (!done[t]) {
      r.failure = "finger '" + model.tendons[t].name + "' did not reach the holding tension: " +
                  "it found no contact";
      return r;
    }
  world.step(static_cast<int>(s.hold_s / dt));
  const Eigen::Vector3d before = world.pom_pose().translation();
  world.release_object();
  world.step(static_cast<int>(s.settle_s / dt));
  r.X_PO = world.object_pose();
  r.release_shift = (world.pom_pose().translation() - before).norm();

  const std::vector<int> touching = world.object_contacts();
  for (const Tendon& t : model.tendons) {
    const int tip = model.joints[t.pulleys.back().joint].child_link;
    if (!std::binary_search(touching.begin(), touching.end(), tip)) {
      r.failure = "fingertip '" + model.links[tip].name + "' lost the object";
      return r;
    }
    for (const Pulley& p : t.pulleys) {
      const JointModel& j = model.joints[p.joint];
      const double q = world.joint_angle(p.joint), margin = 0.01;
      if (q < j.lower + margin || q > j.upper - margin) {
        r.failure = "joint '" + j.name + "' rests on its limit (" + std::to_string(q) +
                    " rad): a clamp, not a fingertip grasp";
        return r;
      }
    }
  }
  r.ok = true;
  return r;
}

}  // namespace ijpf::sim
