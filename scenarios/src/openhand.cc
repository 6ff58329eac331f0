#include "ijpf/scenarios/openhand.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/hardware.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/sim/sim_hand.h"

namespace ijpf::scenarios {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// openhand_node's preventLoadError threshold, in its load units (0.1 % of stall torque).
constexpr double kHoldLoad = 80;

std::string ids_text(const std::vector<int>& ids) {
  std::string s = "[";
  for (std::size_t i = 0; i < ids.size(); ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  return s + "]";
}

}  // namespace

OpenHandMap::OpenHandMap(const OpenHandParams& p, const dynamixel::HandConfig& hw) {
  const std::string in = " (openhand parameters, against " + hw.source + ")";
  if (p.openhand_type != "Model_O")
    throw std::invalid_argument("openhand_type: '" + p.openhand_type + "': this node drives a Model_O only" + in);
  const dynamixel::ServoModel* model = dynamixel::find_model(hw.servo_model);
  if (!model) throw std::invalid_argument(hw.source + ": servo_model: '" + hw.servo_model + "' is not known");
  const std::string expected_type = hw.servo_model.rfind("XM", 0) == 0 ? "XM" : hw.servo_model.rfind("MX", 0) == 0 ? "MX" : "RX";
  if (p.servo_type != expected_type)
    throw std::invalid_argument("servo_type: '" + p.servo_type + "', but the hardware file's servos are " + hw.servo_model +
                                " ('" + expected_type + "')" + in);
  max_enc_ = p.servo_type == "RX" ? 1023 : 4095;
  counts_per_rev_ = model->counts_per_rev;
  // read_load's unit is 0.1 % of the stall torque: the Protocol 1.0 servos' own; the XM430's
  // (whose load is a current) from its stall current, 2.3 A at 12 V.
  stall_torque_nm_ = model->stall_torque_nm > 0 ? model->stall_torque_nm : model->torque_per_amp * 2.3;
  torque_per_amp_ = model->current_unit_a > 0 ? model->torque_per_amp : 0;  // current only where the servo reports one
  if (!(stall_torque_nm_ > 0)) throw std::invalid_argument(hw.source + ": servo_model " + hw.servo_model + ": no stall torque for read_load");
  if (p.servo_ids.size() != kServos)
    throw std::invalid_argument("servo_ids: " + ids_text(p.servo_ids) + ": a Model_O has 4 servos (abduction, right, left, thumb)" + in);
  if (p.motor_offset.size() != kServos)
    throw std::invalid_argument("motor_offset: " + std::to_string(p.motor_offset.size()) + " values; a Model_O has 4" + in);
  for (int i = 0; i < kServos; ++i) {
    const double m = p.motor_offset[i];
    if (!std::isfinite(m) || m < 0 || m + travel_[i] > 1.0 + 1e-9)
      throw std::invalid_argument("motor_offset[" + std::to_string(i) + "]: " + std::to_string(m) + ": must be in [0, " +
                                  std::to_string(1.0 - travel_[i]) + "] (the " + names_[i] + "'s travel " +
                                  std::to_string(travel_[i]) + " must fit in the turn)" + in);
    min_[i] = m;
  }
  if (p.servo_ids[0] != hw.abduction_id)
    throw std::invalid_argument("servo_ids[0] (abduction): " + std::to_string(p.servo_ids[0]) + ", but " + hw.source +
                                " has abduction id " + std::to_string(hw.abduction_id));
  abduction_direction_ = hw.abduction_direction;
  abduction_zero_ = hw.abduction_zero_count;
  abduction_count_ = hw.abduction_zero_count +
                     hw.abduction_direction * std::llround(hw.abduction_hold_deg / 360.0 * counts_per_rev_);
  dir_[0] = 1;  // Model_O.motorDir
  fingers_.resize(kServos);
  for (int i = 1; i < kServos; ++i) {
    int found = -1;
    for (std::size_t k = 0; k < hw.fingers.size(); ++k)
      if (hw.fingers[k].name == names_[i]) found = static_cast<int>(k);
    if (found < 0) throw std::invalid_argument(hw.source + ": fingers: no finger named " + names_[i]);
    const dynamixel::FingerServo& f = hw.fingers[found];
    if (p.servo_ids[i] != f.id)
      throw std::invalid_argument("servo_ids[" + std::to_string(i) + "] (" + names_[i] + "): " + std::to_string(p.servo_ids[i]) +
                                  ", but " + hw.source + " has " + names_[i] + " id " + std::to_string(f.id));
    const int model_dir = i == 2 ? -1 : 1;  // Model_O.motorDir [1, 1, -1, 1]
    if (f.direction != model_dir)
      throw std::invalid_argument(hw.source + ": fingers: " + names_[i] + " direction " + std::to_string(f.direction) +
                                  ", but a Model O's " + names_[i] + " servo turns " + (model_dir > 0 ? "+1" : "-1") +
                                  " (openhand_node's motorDir)");
    dir_[i] = model_dir;
    actuator_[i] = found;
    fingers_[i] = f;
  }
}

// As hands.py writes them, operation for operation (motorMax - motorMin is not exactly the
// travel in floating point), so that a pos gives the count openhand_node would send.
std::int64_t OpenHandMap::count_of(int servo, double a) const {
  const double lo = min_[servo], hi = min_[servo] + travel_[servo];
  const double frac = dir_[servo] > 0 ? lo + a * (hi - lo) : hi - a * (hi - lo);
  return static_cast<std::int64_t>(max_enc_ * frac);  // Python's int(): toward zero
}

double OpenHandMap::normalised(int servo, std::int64_t count) const {
  const double lo = min_[servo], hi = min_[servo] + travel_[servo];
  const double frac = static_cast<double>(count) / max_enc_;
  return dir_[servo] > 0 ? (frac - lo) / (hi - lo) : (hi - frac) / (hi - lo);
}

double OpenHandMap::rad_of_count(int servo, std::int64_t count) const {
  return dynamixel::counts_to_rad(fingers_.at(servo), count, counts_per_rev_);
}

std::int64_t OpenHandMap::count_of_rad(int servo, double u) const {
  return dynamixel::rad_to_counts(fingers_.at(servo), u, counts_per_rev_);
}

double OpenHandMap::abduction_rad() const {
  return abduction_direction_ * static_cast<double>(abduction_count_ - abduction_zero_) * 2 * M_PI / counts_per_rev_;
}

// ---------------------------------------------------------------------------------------------

namespace {

// A shipped scenario's name (heart_small) or a file.
std::string experiment_scenario_file(const std::string& name) {
  if (name.empty()) throw ScenarioError("scenario: missing (a file, or a shipped scenario's name such as heart_small)");
  if (std::filesystem::exists(name)) return name;
  if (name.find('/') == std::string::npos) {
    const std::string stem = name.size() > 5 && name.compare(name.size() - 5, 5, ".yaml") == 0 ? name : name + ".yaml";
    const std::filesystem::path shipped = std::filesystem::path(repository_root()) / "scenarios" / stem;
    if (std::filesystem::exists(shipped)) return shipped.string();
  }
  return find_file(name, "scenario", "run_experiment");
}

Scenario node_scenario(const OpenHandNodeOptions& o) {
  if (o.scenario.empty()) throw std::invalid_argument("scenario: missing (the object in the hand: a scenario file)");
  Scenario sc = load_scenario(experiment_scenario_file(o.scenario));
  if (o.seed) sc.seed = *o.seed;
  if (!(o.period_s > 0.001 && o.period_s <= 1.0))
    throw std::invalid_argument("period_s: " + std::to_string(o.period_s) + ": must be in (0.001, 1] s");
  if (!(o.camera_hz >= 0 && o.camera_hz <= 60))
    throw std::invalid_argument("camera_hz: " + std::to_string(o.camera_hz) + ": must be in [0, 60]");
  if (!(o.experiment_speed >= 0 && std::isfinite(o.experiment_speed)))
    throw std::invalid_argument("experiment_speed: must be >= 0 (0: as fast as it runs)");
  if (o.backend != "sim" && o.backend != "dynamixel")
    throw std::invalid_argument("backend: '" + o.backend + "': expected sim or dynamixel");
  return sc;
}

}  // namespace

OpenHandNode::OpenHandNode(OpenHandNodeOptions options, OpenHandParams params, OpenHandOutputs* outputs)
    : options_(std::move(options)),
      scenario_(node_scenario(options_)),
      hardware_(load_hardware(find_file(options_.hardware, "hardware", "openhand_node"), options_.overrides)),
      map_(params, hardware_),
      outputs_(outputs) {
  resolve_files(&scenario_);
  ref_.assign(OpenHandMap::kServos, 0.f);
}

OpenHandNode::~OpenHandNode() { stop(); }

void OpenHandNode::say(const std::string& m) const {
  if (options_.log) std::fprintf(options_.log, "openhand_node: %s\n", m.c_str()), std::fflush(options_.log);
}

hal::Status OpenHandNode::start_hand() {
  Scenario sc = scenario_;
  sc.period_s = options_.period_s;
  BackendOptions bo;
  bo.hal = options_.backend;
  bo.hardware = options_.hardware;
  bo.overrides = options_.overrides;
  backend_ = make_backend(sc, bo);
  say("configuring " + backend_.description);
  hal::Hand& hand = *backend_.hand;
  if (hal::Status st = hand.configure(); !st.ok()) return st;
  if (hal::Status st = hand.activate(); !st.ok()) return st;
  hal::HandReading r;
  if (hal::Status st = hand.read(&r, nullptr); !st.ok()) return st;
  if (r.positions.size() != 3) return hal::Status::Error(hal::Status::Code::kFailed, "the hand has " + std::to_string(r.positions.size()) + " finger actuators, not 3");
  tracker_ = make_tracker(hand, backend_.object, 3);
  std::lock_guard<std::mutex> lock(mutex_);
  goals_ = r.positions;  // hold where it is
  last_ = r;
  have_reading_ = true;
  hand_error_.clear();
  ref_[0] = static_cast<float>(map_.normalised(0, map_.abduction_count()));
  for (int i = 1; i < OpenHandMap::kServos; ++i)
    ref_[i] = static_cast<float>(map_.normalised(i, map_.count_of_rad(i, r.positions[map_.actuator(i)])));
  return hal::Status::Ok();
}

void OpenHandNode::start() {
  if (running_) return;
  if (hal::Status st = start_hand(); !st.ok()) {
    if (backend_.hand) backend_.hand->deactivate();
    throw std::runtime_error(st.message);
  }
  running_ = true;
  thread_ = std::thread([this] { control_loop(); });
  say("ready: " + std::string(options_.backend == "sim" ? "the twin, paced to the wall clock" : "the hand") + ", period " +
      std::to_string(options_.period_s) + " s");
}

void OpenHandNode::stop_thread() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void OpenHandNode::stop() {
  stop_thread();
  if (backend_.hand) backend_.hand->deactivate();
}

namespace {

// The four servos as /joint_states names them, in openhand's order: the abduction (held, no
// load measured), then each finger's actuator angle and load.
void servo_joints(const OpenHandMap& map, const hal::HandReading& r, std::vector<std::string>* names,
                  std::vector<double>* pos, std::vector<double>* eff) {
  names->push_back("abduction_servo");
  pos->push_back(map.abduction_rad());
  eff->push_back(kNaN);
  for (int i = 1; i < OpenHandMap::kServos; ++i) {
    const int a = map.actuator(i);
    names->push_back(map.name(i) + "_servo");
    pos->push_back(r.positions[a]);
    eff->push_back(r.efforts.size() == r.positions.size() ? r.efforts[a] : kNaN);
  }
}

}  // namespace

void OpenHandNode::publish(const hal::HandReading& r, const hal::CameraFrame* frame) {
  if (!outputs_) return;
  std::vector<std::string> names;
  std::vector<double> pos, eff;
  servo_joints(map_, r, &names, &pos, &eff);
  if (const auto* twin = dynamic_cast<const sim::SimHand*>(backend_.hand.get())) {
    const sim::HandModel& model = twin->world().model();
    for (std::size_t j = 0; j < model.joints.size(); ++j) {
      if (model.joints[j].kind != sim::JointModel::Kind::kRevolute) continue;
      try {
        const double q = twin->world().joint_angle(static_cast<int>(j));
        names.push_back(model.joints[j].name);
        pos.push_back(q);
        eff.push_back(kNaN);
      } catch (const std::out_of_range&) {
        // a joint the twin holds fixed (the abduction's swivels)
      }
    }
  }
  outputs_->joints(names, pos, eff);
  if (frame && !frame->image.empty()) {
    const hal::TrackResult t = tracker_->track(frame->image);
    if (t.ok()) outputs_->pom(t.X_CP.translation());
    outputs_->image(frame->image, backend_.hand->camera());
  }
}

void OpenHandNode::control_loop() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(options_.period_s));
  const int frame_every = options_.camera_hz > 0 ? std::max(1, static_cast<int>(std::lround(1.0 / (options_.camera_hz * options_.period_s)))) : 0;
  hal::Hand& hand = *backend_.hand;
  auto next = clock::now();
  long long tick = 0;
  while (running_) {
    Eigen::VectorXd goals;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      goals = goals_;
    }
    hal::Status st = hand.write(goals);
    const bool want_frame = frame_every > 0 && tick % frame_every == 0;
    hal::HandReading r;
    hal::CameraFrame f;
    if (st.ok()) st = hand.read(&r, want_frame ? &f : nullptr);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (st.ok()) {
        last_ = r;
        hand_error_.clear();
      } else if (hand_error_ != st.message) {
        hand_error_ = st.message;
        say("the hand: " + st.message);
      }
    }
    if (st.ok()) publish(r, want_frame ? &f : nullptr);
    ++tick;
    next += period;
    const auto now = clock::now();
    if (now > next + period) next = now;  // behind (physics slower than the clock): do not race to catch up
    else std::this_thread::sleep_until(next);
  }
}

OpenHandNode::Reply OpenHandNode::refuse_if_busy() const {
  if (busy_) return {1, "an experiment is running; the servos are its until it ends"};
  if (!running_) return {1, "the hand is not running"};
  std::lock_guard<std::mutex> lock(mutex_);
  if (!hand_error_.empty()) return {1, "the hand: " + hand_error_};
  return {};
}

OpenHandNode::Reply OpenHandNode::move_servos(const std::vector<float>& pos) {
  if (Reply r = refuse_if_busy(); r.err) return r;
  const std::size_t n = OpenHandMap::kServos;
  if (pos.size() != 1 && pos.size() != n)
    return {1, "move_servos: " + std::to_string(pos.size()) + " values; expected 1 (every servo) or 4 (abduction, right, left, thumb)"};
  std::vector<float> a(n, pos[0]);
  if (pos.size() == n) a = pos;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(a[i])) return {1, "move_servos: pos[" + std::to_string(i) + "] is not a number"};
    if (a[i] < 0.f || a[i] > 1.f)
      return {1, "move_servos: pos[" + std::to_string(i) + "] = " + std::to_string(a[i]) + " is outside [0, 1]; nothing moved"};
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 1; i < n; ++i)
    goals_[map_.actuator(static_cast<int>(i))] = map_.rad_of_count(static_cast<int>(i), map_.count_of(static_cast<int>(i), a[i]));
  const double held = map_.normalised(0, map_.abduction_count());
  if (std::abs(a[0] - held) > 0.01 && !abduction_warned_) {
    abduction_warned_ = true;
    say("move_servos: the abduction is held at " + std::to_string(held) +
        " (the hardware file's hold angle); its value is kept as ref and not moved to (said once)");
  }
  ref_ = a;
  return {};
}

ServoReadings OpenHandNode::read_servos() {
  ServoReadings s;
  std::lock_guard<std::mutex> lock(mutex_);
  s.ref = ref_;
  if (!have_reading_) return s;
  s.pos.resize(OpenHandMap::kServos);
  s.enc.resize(OpenHandMap::kServos);
  s.enc[0] = static_cast<std::int32_t>(map_.abduction_count());
  s.pos[0] = static_cast<float>(map_.normalised(0, map_.abduction_count()));
  for (int i = 1; i < OpenHandMap::kServos; ++i) {
    const std::int64_t c = map_.count_of_rad(i, last_.positions[map_.actuator(i)]);
    s.enc[i] = static_cast<std::int32_t>(c);
    s.pos[i] = static_cast<float>(map_.normalised(i, c));
  }
  return s;
}

OpenHandNode::Reply OpenHandNode::torque_servos(const std::vector<std::int32_t>&, const std::vector<float>&) {
  return {1, "torque_servos: torque control is not offered by ijpf's HAL (position control only); nothing changed"};
}

OpenHandNode::Reply OpenHandNode::set_operating_mode(const std::vector<bool>& pos_control, const std::vector<std::int32_t>& idx) {
  if (Reply r = refuse_if_busy(); r.err) return r;
  if (pos_control.size() != idx.size())
    return {1, "set_operating_mode: " + std::to_string(pos_control.size()) + " modes for " + std::to_string(idx.size()) + " servos"};
  for (std::size_t k = 0; k < idx.size(); ++k) {
    if (idx[k] < 0 || idx[k] >= OpenHandMap::kServos)
      return {1, "set_operating_mode: servo index " + std::to_string(idx[k]) + " is not 0 to 3"};
    if (!pos_control[k]) return {1, "set_operating_mode: torque mode is not offered (position control only); nothing changed"};
  }
  return {};  // every servo is in position control already
}

OpenHandNode::Reply OpenHandNode::hold_servos(std::int32_t offset_scale) {
  if (Reply r = refuse_if_busy(); r.err) return r;
  const std::vector<float> load = read_load();
  std::lock_guard<std::mutex> lock(mutex_);
  for (int i = 1; i < OpenHandMap::kServos; ++i) {
    if (!(std::abs(load[i]) > kHoldLoad)) continue;
    const int a = map_.actuator(i);
    std::int64_t c = map_.count_of_rad(i, last_.positions[a]) + static_cast<std::int64_t>(offset_scale) * 10;
    c = std::clamp<std::int64_t>(c, 0, map_.max_enc());
    goals_[a] = map_.rad_of_count(i, c);
  }
  return {};
}

std::vector<float> OpenHandNode::read_load() {
  std::vector<float> out(OpenHandMap::kServos, static_cast<float>(kNaN));
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_reading_ || last_.efforts.size() != last_.positions.size()) return out;
  for (int i = 1; i < OpenHandMap::kServos; ++i)
    out[i] = static_cast<float>(map_.direction(i) * last_.efforts[map_.actuator(i)] / map_.stall_torque_nm() * 1000.0);
  return out;
}

std::vector<float> OpenHandNode::read_current() {
  std::vector<float> out(OpenHandMap::kServos, static_cast<float>(kNaN));
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_reading_ || last_.efforts.size() != last_.positions.size()) return out;
  for (int i = 1; i < OpenHandMap::kServos; ++i)
    out[i] = map_.torque_per_amp() > 0
                 ? static_cast<float>(map_.direction(i) * last_.efforts[map_.actuator(i)] / map_.torque_per_amp() * 1000.0)
                 : 0.f;
  return out;
}

std::vector<float> OpenHandNode::read_temperature() {
  return std::vector<float>(OpenHandMap::kServos, static_cast<float>(kNaN));
}

namespace {

// Publishes what the experiment's loop samples, and paces the twin to the wall clock.
class ExperimentObserver : public Observer {
 public:
  ExperimentObserver(std::function<void(const Sample&, bool)> publish, double speed, double camera_hz)
      : publish_(std::move(publish)), speed_(speed), camera_hz_(camera_hz) {}
  void on_sample(const Sample& s) override {
    using clock = std::chrono::steady_clock;
    if (!started_) {
      started_ = true;
      wall0_ = clock::now();
      stamp0_ = s.reading.stamp;
    } else if (speed_ > 0) {
      std::this_thread::sleep_until(wall0_ + std::chrono::duration_cast<clock::duration>(
                                                 std::chrono::duration<double>((s.reading.stamp - stamp0_) / speed_)));
    }
    const double t = std::chrono::duration<double>(clock::now() - wall0_).count();
    const bool image = camera_hz_ > 0 && (last_image_ < 0 || t - last_image_ >= 1.0 / camera_hz_ - 1e-3);
    if (image) last_image_ = t;
    publish_(s, image);
  }
  // Identification's J^+, as metrics.json's identification block (re-identifications along the
  // path are in its reidentifications).
  void on_identified(const Identification& id) override {
    if (id.reidentification == 0) jinv = id.jinv;
  }
  Eigen::MatrixXd jinv;

 private:
  std::function<void(const Sample&, bool)> publish_;
  double speed_, camera_hz_;
  bool started_ = false;
  std::chrono::steady_clock::time_point wall0_;
  double stamp0_ = 0, last_image_ = -1;
};

}  // namespace

ExperimentReply OpenHandNode::run_experiment(const ExperimentRequest& req) {
  ExperimentReply reply;
  std::unique_lock<std::mutex> one(experiment_mutex_, std::try_to_lock);
  if (!one.owns_lock()) {
    reply.err = 1;
    reply.message = "an experiment is already running";
    return reply;
  }
  if (!backend_.hand || !running_) {
    reply.err = 1;
    reply.message = "the hand is not running";
    return reply;
  }
  Scenario sc;
  std::string csv;
  try {
    std::vector<std::string> sets = req.sets;
    if (!req.path_mm.empty()) {
      // The request's path, as a CSV path file (x,y,z in mm from the start).
      std::filesystem::create_directories("runs");
      csv = (std::filesystem::absolute("runs") / ("ros-path-" + std::to_string(::getpid()) + ".csv")).string();
      std::ofstream f(csv);
      for (const Eigen::Vector3d& p : req.path_mm) {
        if (!p.allFinite()) throw ScenarioError("path: a point is not a number");
        f << p.x() << "," << p.y() << "," << p.z() << "\n";
      }
      if (!f) throw ScenarioError("path: cannot write " + csv);
      sets.push_back("path.kind=csv");
      sets.push_back("path.file=" + csv);
    }
    sc = load_scenario(experiment_scenario_file(req.scenario), sets);
    if (req.seed) sc.seed = req.seed;
  } catch (const std::exception& e) {
    reply.err = 1;
    reply.message = e.what();
    return reply;
  }
  busy_ = true;
  stop_thread();
  const hal::CameraIntrinsics camera = backend_.hand->camera();
  const bool on_hand = options_.backend != "sim";
  if (on_hand) {  // the experiment opens the port itself
    backend_.hand->deactivate();
    backend_ = Backend{};
  }
  say("run_experiment: " + sc.name + " seed " + std::to_string(sc.seed) + (on_hand ? " on the hand" : " on a fresh twin"));
  RunOptions ro;
  ro.backend.hal = options_.backend;
  ro.backend.hardware = options_.hardware;
  ro.backend.overrides = options_.overrides;
  ro.out = req.out;
  ro.video = req.video;
  ro.identify_only = req.identify_only;
  ro.progress = options_.log;
  const OpenHandMap& map = map_;
  ExperimentObserver obs(
      [this, &map, &camera](const Sample& s, bool image) {
        if (!outputs_) return;
        std::vector<std::string> names;
        std::vector<double> pos, eff;
        servo_joints(map, s.reading, &names, &pos, &eff);
        outputs_->joints(names, pos, eff);
        if (s.pom) outputs_->pom(*s.pom);
        if (image && !s.frame.image.empty()) outputs_->image(s.frame.image, camera);
      },
      on_hand ? 0.0 : options_.experiment_speed, options_.camera_hz);
  ro.observers.push_back(&obs);
  ro.windowed_reads = false;  // the image topic shows whole frames
  try {
    const RunReport rr = scenarios::run_experiment(sc, ro);
    reply.exit_code = rr.exit_code;
    reply.out = rr.out;
    reply.metrics = rr.summary;
    reply.jinv = obs.jinv;
    reply.message = rr.outcome.ok() ? "" : rr.outcome.message;
  } catch (const std::exception& e) {
    reply.err = 1;
    reply.message = e.what();
  }
  if (!csv.empty()) std::filesystem::remove(csv);
  // The node's own hand again.
  if (on_hand) {
    if (hal::Status st = start_hand(); !st.ok()) {
      say("after the experiment, the hand did not start again: " + st.message);
      std::lock_guard<std::mutex> lock(mutex_);
      hand_error_ = st.message;
    }
  }
  if (backend_.hand) {
    running_ = true;
    thread_ = std::thread([this] { control_loop(); });
  }
  busy_ = false;
  return reply;
}

}  // namespace ijpf::scenarios
