// The twin behind hal::Hand: the Bullet world with one grasped object, its servos (quantized
// goals and encoders), and the rendered in-palm camera. configure() loads the descriptions and
// establishes the grasp; each write() advances simulated time by one control period.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "ijpf/hal/hand.h"
#include "ijpf/sim/grasp.h"
#include "ijpf/sim/hand_world.h"
#include "ijpf/sim/renderer.h"

namespace ijpf::sim {

struct SimHandSettings {
  std::string hand_urdf = "urdf/model_o.urdf";
  std::string object_urdf;
  WorldSettings world;
  GraspSettings grasp;            // how configure() closes the hand on the object
  ImageEffects image;             // realism of the camera (pixel noise, blur, light)
  hal::CameraIntrinsics camera;
  std::uint64_t seed = 1;         // the pixel noise
  double control_period = 0.12;   // s of simulated time per write()
  double goal_range = 0.6;        // rad: goals are clamped to the grasp's goals +- this
  // A goal within this many counts of the present position is not moved to. A servo only ever
  // receives whole counts, so the deadband is judged on the goal rounded to counts, when that
  // goal changes (the same goal written again, as a hold does, is not judged again).
  int deadband_ticks = 0;
  // This trial's grasp, as a person handing the object over and the object's own variation make
  // it differ from trial to trial (drawn per seed by the scenario; these defaults: the object's
  // own placement, friction and mass). Servo zero offsets: world.servo.zero_offset_counts.
  Eigen::Vector2d placement_offset = Eigen::Vector2d::Zero();  // m, in the palm plane
  double yaw_offset = 0.0;        // rad about the palm normal
  double friction_scale = 1.0;    // of the object's friction against the pads (and torsional friction)
  double mass_scale = 1.0;        // of the object's mass and inertia
};

class SimHand : public hal::Hand {
 public:
  explicit SimHand(SimHandSettings settings);
  ~SimHand() override;

  std::string name() const override { return "sim"; }
  int actuators() const override { return 3; }
  const hal::CameraIntrinsics& camera() const override { return settings_.camera; }

  hal::Status configure() override;
  hal::Status activate() override;
  hal::Status deactivate() override;
  hal::Status read(hal::HandReading* reading, hal::CameraFrame* frame) override;
  // The twin renders just the window (the next frame's only): the cost of rendering scales with
  // the pixels drawn.
  void request_region(const cv::Rect& region) override { region_ = region; }
  hal::Status write(const Eigen::VectorXd& goals) override;

  // write() in two parts, for a driver that paces the twin itself (the twin server): the goals
  // as write() takes them (clamped to the grasp's range, rounded to whole counts, and a changed
  // goal within the deadband of where the servo is now not moved to), and simulated time moved
  // on by `steps` physics steps.
  hal::Status set_goals(const Eigen::VectorXd& goals);
  void advance(int steps);
  const ImageEffects& image_effects() const { return settings_.image; }
  std::uint64_t seed() const { return settings_.seed; }

  // Ground truth, for tests and metrics only (the loop never sees it): the POM in the camera
  // frame, and the world itself.
  Eigen::Isometry3d true_pom_in_camera() const;
  const HandWorld& world() const;
  HandWorld& world();  // for disturbances (HandWorld::push_object, ...), not for the loop
  const ObjectModel& object() const;  // as simulated: with this trial's friction and mass
  // The servo goals the grasp closed to (rad, encoder frame), after configure().
  const Eigen::VectorXd& grasp_goals() const { return grasp_goals_; }
  // An outside view of the hand for videos.
  cv::Mat render_outside();

 private:
  SimHandSettings settings_;
  std::unique_ptr<HandModel> model_;
  std::unique_ptr<ObjectModel> object_;
  std::unique_ptr<HandWorld> world_;
  std::unique_ptr<Renderer> renderer_;
  Eigen::VectorXd grasp_goals_;
  std::vector<long long> written_counts_;  // the last goal each servo was given, whole counts (encoder frame)
  bool active_ = false;
  cv::Rect region_;  // the next frame's window; empty: the whole image
};

}  // namespace ijpf::sim
