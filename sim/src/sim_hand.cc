#include "ijpf/sim/sim_hand.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

#include "ijpf/hal/profile.h"
#include "ijpf/sim/grasp.h"

namespace ijpf::sim {

using hal::Status;

SimHand::SimHand(SimHandSettings settings) : settings_(std::move(settings)) {}
SimHand::~SimHand() = default;

Status SimHand::configure() {
  try {
    settings_.camera.validate();
    model_ = std::make_unique<HandModel>(load_hand_model(settings_.hand_urdf));
    object_ = std::make_unique<ObjectModel>(load_object_model(settings_.object_urdf));
    if (!(settings_.friction_scale > 0) || !(settings_.mass_scale > 0) || !std::isfinite(settings_.friction_scale) ||
        !std::isfinite(settings_.mass_scale) || !settings_.placement_offset.allFinite() || !std::isfinite(settings_.yaw_offset))
      throw std::invalid_argument("sim: the grasp's variation (placement, yaw, friction and mass scales) must be finite, scales > 0");
    // Uniform density: mass and inertia scale together.
    object_->friction *= settings_.friction_scale;
    object_->spinning_friction *= settings_.friction_scale;
    object_->link.mass *= settings_.mass_scale;
    object_->link.inertia *= settings_.mass_scale;
    world_ = std::make_unique<HandWorld>(*model_, settings_.world);
    renderer_ = std::make_unique<Renderer>(settings_.seed);
  } catch (const std::exception& e) {
    return Status::Error(Status::Code::kFailed, e.what());
  }
  Placement place = default_placement(*object_);
  place.xy += settings_.placement_offset;
  place.yaw += settings_.yaw_offset;
  const GraspResult g = establish_grasp(*world_, *object_, place, settings_.grasp);
  if (!g.ok) return Status::Error(Status::Code::kFailed, object_->name + ": no grasp: " + g.failure);
  grasp_goals_ = Eigen::Map<const Eigen::VectorXd>(g.servo_goals.data(), g.servo_goals.size());
  written_counts_.clear();  // the grasp set the goals itself: the next ones are all new
  return Status::Ok();
}

Status SimHand::activate() {
  if (!world_) return Status::Error(Status::Code::kNotConfigured, "sim: activate before configure");
  active_ = true;
  return Status::Ok();
}

Status SimHand::deactivate() {
  active_ = false;
  return Status::Ok();
}

Status SimHand::read(hal::HandReading* reading, hal::CameraFrame* frame) {
  if (!world_) return Status::Error(Status::Code::kNotConfigured, "sim: read before configure");
  if (reading) {
    reading->positions.resize(actuators());
    reading->efforts.resize(actuators());
    for (int t = 0; t < actuators(); ++t) {
      reading->positions[t] = world_->servo_present(t);
      // What the servo feels: the tendon's tension on its spool.
      reading->efforts[t] = world_->model().tendons[t].spool_radius * world_->tendon_tension(t);
    }
    reading->stamp = world_->time();
  }
  if (frame) {
    const hal::profile::Scope timed(hal::profile::Part::kPalmRender);
    const cv::Rect image(0, 0, settings_.camera.width, settings_.camera.height);
    const cv::Rect region = region_ & image;
    region_ = cv::Rect();
    frame->region = region;
    frame->image = renderer_->render(twin_scene(*world_, false), palm_camera_pose(*world_), settings_.camera,
                                     settings_.image, region.empty() ? image : region);
    frame->stamp = world_->time();
  }
  return Status::Ok();
}

Status SimHand::write(const Eigen::VectorXd& goals) {
  const Status st = set_goals(goals);
  if (st.ok()) advance(static_cast<int>(std::lround(settings_.control_period / world_->time_step())));
  return st;
}

void SimHand::advance(int steps) {
  if (world_ && steps > 0) world_->step(steps);
}

Status SimHand::set_goals(const Eigen::VectorXd& goals) {
  if (!world_) return Status::Error(Status::Code::kNotConfigured, "sim: write before configure");
  if (!active_) return Status::Error(Status::Code::kNotActive, "sim: write while not active");
  if (goals.size() != actuators() || !goals.allFinite())
    return Status::Error(Status::Code::kBadInput, "sim: goals must be " + std::to_string(actuators()) +
                                                      " finite servo angles");
  const double count = 2 * M_PI / settings_.world.servo.counts_per_rev;
  written_counts_.resize(static_cast<std::size_t>(actuators()), std::numeric_limits<long long>::min());
  for (int t = 0; t < actuators(); ++t) {
    const double g = std::clamp(goals[t], grasp_goals_[t] - settings_.goal_range, grasp_goals_[t] + settings_.goal_range);
    // What the servo receives: whole counts. The same goal again changes nothing.
    const long long c = std::llround(g / count);
    if (c == written_counts_[static_cast<std::size_t>(t)]) continue;
    written_counts_[static_cast<std::size_t>(t)] = c;
    // A servo's deadband: a new goal this close to where it is does not move it.
    const double present = world_->servo_present(t);
    world_->set_servo_goal(t, std::abs(static_cast<double>(c) * count - present) <= (settings_.deadband_ticks + 1e-9) * count
                                  ? present
                                  : static_cast<double>(c) * count);
  }
  return Status::Ok();
}

Eigen::Isometry3d SimHand::true_pom_in_camera() const {
  return palm_camera_pose(*world_).inverse() * world_->pom_pose();
}
const HandWorld& SimHand::world() const { return *world_; }
HandWorld& SimHand::world() { return *world_; }
const ObjectModel& SimHand::object() const { return *object_; }
cv::Mat SimHand::render_outside() {
  const hal::profile::Scope timed(hal::profile::Part::kOutsideRender);
  return renderer_->render(twin_scene(*world_, true), outside_camera_pose(), settings_.camera, {});
}

}  // namespace ijpf::sim
