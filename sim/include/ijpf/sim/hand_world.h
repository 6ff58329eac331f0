// The Model O in Bullet (float64): a fixed-base btMultiBody built from the HandModel, tendon and
// spring torques applied every internal step. No Bullet type leaves sim/.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "ijpf/sim/hand_model.h"
#include "ijpf/sim/object_model.h"

namespace ijpf::sim {

// A position-controlled servo winding a tendon spool, as an XM430 in current-based position mode:
// the goal is quantized to encoder counts, the shaft moves toward it at most at the profile
// velocity, and it yields where the tendon's load would exceed the torque (current) limit, so
// the spool angle is min(kinematic target, angle at which r_spool T = torque_limit).
struct ServoSettings {
  double counts_per_rev = 4096;      // XM430 12-bit encoder
  double profile_velocity = 4.8;     // rad/s; 46 rpm, the XM430-W350's no-load speed at 12 V
  // N m. openhand_node's max_torque 0.4 -> 0.4 x 648 units x 2.69 mA = 0.70 A of 2.3 A stall
  // current at 4.1 N m: about 1.25 N m [EST].
  double torque_limit = 1.25;
  // Each servo's zero offset (encoder counts, per tendon; empty: none): where the encoder's
  // count 0 sits relative to the spool angle the tendon data are given at. A horn is never
  // mounted at exactly the same angle twice, so the tendon's slack angle and the quantization's
  // phase differ a little from hand to hand. Goals and readings are in the encoder's frame.
  std::vector<double> zero_offset_counts;
};

struct WorldSettings {
  double time_step = 1e-3;  // s; one internal Bullet step per step() (twin-notes.md)
  // Sequential-impulse iterations per step, and whether each contact's impulses start from the
  // last step's (Bullet's articulated warm starting, off in Bullet by default). Measured against
  // a converged solve (0.5 ms, 100 cold iterations) on every object's grasp (BENCHMARKS.md,
  // issue 15): 30 warm-started iterations are as close to it as 50 cold ones and 1.3 to 1.4
  // times as fast, and the held-out Table II is the same within what the last bits of the
  // arithmetic do. 20 warm-started iterations doubled the drift after 500 moves; a 2 ms step
  // was twice as fast and its Jacobians up to 14% off.
  int solver_iterations = 30;
  bool articulated_warmstarting = true;
  // The solver stops before solver_iterations once the sum over its rows of the squared
  // velocity change of an iteration is below this (Bullet's least-squares residual threshold,
  // (m/s)^2); 0 runs every iteration.
  double residual_threshold = 0.0;
  // The contact solver:
  // - "si", the twin's: Bullet's multibody sequential impulses, with each contact's friction
  //   projected onto its cone by a square root where Bullet takes atan2, sin and cos (the same
  //   projection to rounding; `bench twin` 1.20 to 1.25 times as fast, BENCHMARKS.md issue 15);
  // - "bullet-si", Bullet's btMultiBodyConstraintSolver as shipped, and "si-atan2", the twin's
  //   iteration with Bullet's trigonometric projection, which reproduces "bullet-si" bit for bit
  //   (a test): both kept to check "si" against;
  // - "mlcp", Bullet's mixed LCP solver with Dantzig's method, for measurement only (`ijpf bench
  //   twin --solver`). It is
  // 1.5 to 2.4 times as fast, but it solves a different contact model: Bullet's multibody MLCP
  // leaves out the torsional (spinning) friction rows and bounds friction by a box, not a cone.
  // Its Jacobians are 15% (at most 42%) from the converged solve, where these settings are 2.2%.
  std::string solver = "si";
  // m/s^2 in the palm frame. The default mounting is palm up, as on the paper's hand: the camera
  // in the palm looks up at the tag on the object's lower face, gravity pulls toward the palm.
  // Turned over: (0, 0, +9.81). Zero for statics in free air.
  Eigen::Vector3d gravity_P = Eigen::Vector3d(0, 0, -9.81);
  ServoSettings servo;
};

class HandWorld {
 public:
  // The swivel joints of the abduction are held at the model's hold angle (fixed joints).
  HandWorld(const HandModel& model, const WorldSettings& settings);
  ~HandWorld();
  HandWorld(const HandWorld&) = delete;
  HandWorld& operator=(const HandWorld&) = delete;

  const HandModel& model() const { return model_; }

  // Tendon drive: the goal (rad) of the servo that winds the tendon's spool, or a tension forced
  // directly (N, >= 0; a weight hung on the tendon, for statics). A NaN tension returns the
  // tendon to its servo.
  void set_servo_goal(int tendon, double goal);
  void set_tendon_tension(int tendon, double tension);
  double servo_angle(int tendon) const;    // rad, the shaft (continuous), in the encoder's frame
  double servo_present(int tendon) const;  // rad, as the encoder reports it (whole counts)

  void step(int steps = 1);
  double time() const;
  double time_step() const;

  double joint_angle(int joint) const;     // rad, revolute joints of the model
  double joint_velocity(int joint) const;  // rad/s
  double tendon_tension(int tendon) const; // N, as applied in the last step
  // Pose of a model link in the palm frame.
  Eigen::Isometry3d link_pose(int link) const;

  // The grasped object: a free rigid body held by frictional contact alone (no weld). One at a
  // time; X_PO is its pose in the palm frame. While held_in_place, a 6-DoF constraint keeps it
  // where it is (a person handing it to the hand); release_object() lets go.
  void add_object(const ObjectModel& object, const Eigen::Isometry3d& X_PO, bool held_in_place);
  void release_object();
  bool has_object() const;
  const ObjectModel& object() const;  // the object added (throws if none)
  Eigen::Isometry3d object_pose() const;  // X_PO
  Eigen::Isometry3d pom_pose() const;     // X_PP: the point of manipulation in the palm frame
  Eigen::Vector3d object_velocity() const;  // m/s, of its centre

  // Disturbances, for drift scenarios (issue 19): what changes a grasp part way along a path.
  // A force and a torque (palm frame, N and N m) on the object's centre of mass, held for
  // `duration` s of simulated time from now (a push; a new call replaces an unfinished one).
  void push_object(const Eigen::Vector3d& force_P, const Eigen::Vector3d& torque_P, double duration);
  // The object's friction (and torsional friction) against the pads from now on: `scale` times
  // the coefficient it was added with.
  void scale_object_friction(double scale);
  // A tendon that lengthens by `length` m (it creeps or slips on its spool): the spool angle at
  // which it becomes taut moves on by length / spool radius, so its tension at the same servo
  // angle falls by up to stiffness x length. Negative: it shortens.
  void lengthen_tendon(int tendon, double length);
  // Model links touching the object now (contact points closer than 0.5 mm).
  std::vector<int> object_contacts() const;
  // Contact forces on the object from the solver's impulses of the last step, one entry per
  // touching link: the link, the total force it exerts on the object (palm frame, N: normal
  // push and friction), the normal part's magnitude, and the point where the force acts
  // (the contact points' mean weighted by their normal forces). Ground truth for statics
  // tests and grasp diagnostics; a real hand has no such sensor.
  struct ContactForce {
    int link = -1;
    Eigen::Vector3d force_P = Eigen::Vector3d::Zero();
    double normal_force = 0.0;
    Eigen::Vector3d point_P = Eigen::Vector3d::Zero();
  };
  std::vector<ContactForce> object_contact_forces() const;

 private:
  struct Impl;
  const HandModel& model_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ijpf::sim
