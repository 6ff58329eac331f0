// The Model O in Bullet (float64): a fixed-base btMultiBody built from the HandModel, tendon and
// spring torques applied every internal step. No Bullet type leaves sim/.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "ijpf/sim/hand_model.h"

namespace ijpf::sim {

struct WorldSettings {
  double time_step = 1e-3;  // s; one internal Bullet step per step() (twin-notes.md)
  int solver_iterations = 50;
  Eigen::Vector3d gravity_P = Eigen::Vector3d::Zero();  // m/s^2 in the palm frame
};

class HandWorld {
 public:
  // The swivel joints of the abduction are held at the model's hold angle (fixed joints).
  HandWorld(const HandModel& model, const WorldSettings& settings);
  ~HandWorld();
  HandWorld(const HandWorld&) = delete;
  HandWorld& operator=(const HandWorld&) = delete;

  const HandModel& model() const { return model_; }

  // Tendon drive: the spool angle (rad) winds the tendon (tension from the excursion), or a
  // tension forced directly (N, >= 0; a weight hung on the tendon, for statics). A NaN tension
  // returns the tendon to its spool.
  void set_spool_angle(int tendon, double theta);
  void set_tendon_tension(int tendon, double tension);

  void step(int steps = 1);
  double time() const;

  double joint_angle(int joint) const;     // rad, revolute joints of the model
  double joint_velocity(int joint) const;  // rad/s
  double tendon_tension(int tendon) const; // N, as applied in the last step
  // Pose of a model link in the palm frame.
  Eigen::Isometry3d link_pose(int link) const;

 private:
  struct Impl;
  const HandModel& model_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ijpf::sim
