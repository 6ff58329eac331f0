#include "ijpf/scenarios/backend.h"

#include <cmath>

#include "ijpf/dynamixel/dynamixel_hand.h"
#include "ijpf/filter/rng.h"
#include "ijpf/sim/hand_model.h"
#include "ijpf/sim/sim_hand.h"

namespace ijpf::scenarios {
namespace {

class TwinTruth : public GroundTruth {
 public:
  explicit TwinTruth(sim::SimHand& hand) : hand_(hand) {}
  Eigen::Vector3d pom_in_camera() const override { return hand_.true_pom_in_camera().translation(); }
  Eigen::VectorXd tendon_tensions() const override {
    Eigen::VectorXd t(hand_.actuators());
    for (int i = 0; i < t.size(); ++i) t[i] = hand_.world().tendon_tension(i);
    return t;
  }
  cv::Mat outside_view() override { return hand_.render_outside(); }

 private:
  sim::SimHand& hand_;
};

}  // namespace

GraspDraw draw_grasp(const Scenario& sc) {
  filter::Rng rng(sc.seed, 0x6772617370ULL);  // "grasp"
  double u[8];
  for (double& x : u) x = 2 * rng.uniform() - 1;  // uniform in [-1, 1)
  GraspDraw d;
  d.varied = sc.vary_grasp;
  if (!sc.vary_grasp) return d;
  d.placement = 1e-3 * sc.placement_mm * Eigen::Vector2d(u[0], u[1]);
  d.yaw = sc.yaw_deg * M_PI / 180 * u[2];
  d.friction_scale = 1 + sc.friction_frac * u[3];
  d.mass_scale = 1 + sc.mass_frac * u[4];
  for (int i = 0; i < 3; ++i) d.servo_offset_counts[i] = sc.servo_offset_counts * u[5 + i];
  return d;
}

nlohmann::json to_json(const GraspDraw& d) {
  auto r4 = [](double v) { return std::round(v * 1e4) / 1e4; };
  nlohmann::json offsets = nlohmann::json::array();
  for (double o : d.servo_offset_counts) offsets.push_back(r4(o));
  return {{"varied", d.varied},
          {"placement_mm", {r4(1e3 * d.placement.x()), r4(1e3 * d.placement.y())}},
          {"yaw_deg", r4(d.yaw * 180 / M_PI)},
          {"friction_scale", r4(d.friction_scale)},
          {"mass_scale", r4(d.mass_scale)},
          {"servo_offset_counts", offsets}};
}

Backend make_backend(const Scenario& scenario, const BackendOptions& o) {
  Scenario sc = scenario;
  resolve_files(&sc);
  Backend b;
  try {
    b.object = sim::load_object_model(sc.object);
  } catch (const sim::HandModelError& e) {
    throw ScenarioError(sc.source + ": object: " + e.what());
  }
  if (sc.tag_id >= 0 && sc.tag_id != b.object.tag_id)
    throw ScenarioError(sc.source + ": pom.tag_id: " + std::to_string(sc.tag_id) + ", but " + sc.object +
                        " carries tag " + std::to_string(b.object.tag_id));
  if (sc.tag_size_mm > 0 && std::abs(sc.tag_size_mm * 1e-3 - b.object.tag_size) > 1e-6)
    throw ScenarioError(sc.source + ": pom.tag_size_mm does not match " + sc.object);
  if (o.hal == "sim") {
    // The hand description, checked now (bad input, exit 2) rather than when the twin is built.
    try {
      (void)sim::load_hand_model(sc.hand);
    } catch (const sim::HandModelError& e) {
      throw ScenarioError(sc.source + ": hand: " + e.what());
    }
    sim::SimHandSettings hs;
    hs.hand_urdf = sc.hand;
    hs.object_urdf = sc.object;
    hs.image.pixel_noise = sc.pixel_noise;
    hs.image.blur_sigma = sc.blur;
    hs.image.light = sc.light;
    hs.world.servo.counts_per_rev = sc.servo_ticks_per_rev;
    hs.seed = sc.seed;
    hs.control_period = sc.period_s;
    hs.deadband_ticks = sc.deadband_ticks;
    hs.grasp.holding_tension = sc.holding_tension_n;
    hs.goal_range = sc.range_rad + sc.explore_rad;
    // This trial's grasp.
    const GraspDraw d = draw_grasp(sc);
    hs.placement_offset = d.placement;
    hs.yaw_offset = d.yaw;
    hs.friction_scale = d.friction_scale;
    hs.mass_scale = d.mass_scale;
    if (d.varied) hs.world.servo.zero_offset_counts = d.servo_offset_counts;
    b.grasp = d;
    auto hand = std::make_unique<sim::SimHand>(hs);
    b.truth = std::make_unique<TwinTruth>(*hand);
    b.hand = std::move(hand);
    b.description = "the twin, grasping " + sc.object;
  } else if (o.hal == "dynamixel") {
    dynamixel::HandConfig hw = load_hardware(find_file(o.hardware, "--hardware", "ijpf"), o.overrides);
    if (hw.camera.empty() || hw.camera == "none")
      throw std::invalid_argument(o.hardware + ": camera.source: a scenario needs the palm camera (not 'none')");
    b.description = "hardware " + o.hardware + " on " + hw.port + " at " + std::to_string(hw.baud) + " baud, camera " + hw.camera;
    b.hand = std::make_unique<dynamixel::DynamixelHand>(hw, sc.period_s);
  } else {
    throw std::invalid_argument("backend: '" + o.hal + "': expected sim or dynamixel");
  }
  return b;
}

}  // namespace ijpf::scenarios
