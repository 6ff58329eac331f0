#include "ijpf/dynamixel/dynamixel_hand.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <thread>

#include "ijpf/hal/stop.h"

namespace ijpf::dynamixel {
namespace {
using hal::Status;
using Code = hal::Status::Code;

bool is_index(const std::string& s) { return !s.empty() && s.size() < 4 && std::all_of(s.begin(), s.end(), ::isdigit); }
}  // namespace

void HandConfig::validate() const {
  auto bad = [&](const std::string& key, const std::string& what) { throw std::invalid_argument(source + ": " + key + ": " + what); };
  const ServoModel* m = find_model(servo_model);
  if (!m) bad("servo_model", "expected XM430-W350, MX-28 or RX-28; got '" + servo_model + "'");
  if (abduction_direction != 1 && abduction_direction != -1) bad("abduction.direction", "expected 1 or -1");
  if (fingers.size() != 3) bad("fingers", "expected 3 finger servos (thumb, right, left); got " + std::to_string(fingers.size()));
  std::vector<int> ids{abduction_id};
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    const FingerServo& f = fingers[i];
    const std::string k = "fingers[" + std::to_string(i) + "]";
    if (f.id < 0 || f.id > 252) bad(k + ".id", "expected 0 to 252");
    if (std::find(ids.begin(), ids.end(), f.id) != ids.end()) bad(k + ".id", "servo ID " + std::to_string(f.id) + " used twice");
    ids.push_back(f.id);
    if (f.direction != 1 && f.direction != -1) bad(k + ".direction", "expected 1 or -1");
    if (f.open_count < 0 || f.open_count > m->max_count) bad(k + ".open_count", "expected 0 to " + std::to_string(m->max_count) + " for " + m->name);
    if (!(f.max_rad > 0)) bad(k + ".max_rad", "expected > 0");
    const std::int64_t end = rad_to_counts(f, f.max_rad, m->counts_per_rev);
    if (end < 0 || end > m->max_count)
      bad(k + ".max_rad", "the closed end lands at count " + std::to_string(end) + ", outside the servo's range (0 to " +
                              std::to_string(m->max_count) + ")");
  }
  if (m->protocol == Protocol::k2 && !(current_limit_ma > 0 && current_limit_ma <= 1193 * 2.69))
    bad("limits.current_ma", "expected 0 to 3209 mA (XM430 Current Limit)");
  if (m->protocol == Protocol::k1 && !(torque_limit > 0 && torque_limit <= 1)) bad("limits.torque_limit", "expected 0 to 1");
  if (!camera.empty() && camera != "none" && calibration.empty())
    bad("camera.calibration", "required with a camera (an OpenCV calibration file; see docs/lab-guide.md)");
}

double counts_to_rad(const FingerServo& f, std::int64_t count, double counts_per_rev) {
  return f.direction * static_cast<double>(count - f.open_count) * 2 * M_PI / counts_per_rev;
}

std::int64_t rad_to_counts(const FingerServo& f, double u, double counts_per_rev) {
  return f.open_count + f.direction * std::llround(u * counts_per_rev / (2 * M_PI));
}

DynamixelHand::DynamixelHand(HandConfig config, double control_period)
    : config_(std::move(config)), control_period_(control_period) {
  config_.validate();
  model_ = find_model(config_.servo_model);
}

DynamixelHand::~DynamixelHand() {
  deactivate();
  stop_grabber();
}

double DynamixelHand::now() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

std::vector<std::uint8_t> DynamixelHand::all_ids() const {
  std::vector<std::uint8_t> ids;
  for (const FingerServo& f : config_.fingers) ids.push_back(static_cast<std::uint8_t>(f.id));
  ids.push_back(static_cast<std::uint8_t>(config_.abduction_id));
  return ids;
}

std::string DynamixelHand::servo_name(int id) const {
  for (const FingerServo& f : config_.fingers)
    if (f.id == id) return "servo " + std::to_string(id) + " (" + f.name + ")";
  return "servo " + std::to_string(id) + " (abduction)";
}

const BusCounters& DynamixelHand::bus_counters() const {
  static const BusCounters none;
  return bus_ ? bus_->counters() : none;
}

hal::Status DynamixelHand::configure() {
  t0_ = std::chrono::steady_clock::now();
  // Configuring again starts over: the port is exclusive, so the old one is closed first.
  if (active_) deactivate();
  configured_ = false;
  stop_grabber();
  capture_.reset();
  bus_.reset();
  if (port_) hal::disarm_emergency_write(port_->native_handle());
  port_.reset();
  try {
    port_ = std::make_unique<SerialPort>(config_.port, config_.baud);
  } catch (const SerialError& e) {
    return Status::Error(Code::kFailed, e.what());
  }
  // A USB adapter's latency timer holds every reply back by up to its length: ROBOTIS's SDK
  // waits twice the timer plus 2 ms beyond the bytes' time. A timeout under that finds no servo
  // (FTDI's default 16 ms against the shipped 20 ms): say so, with the fix, before any ping.
  const double latency = usb_latency_timer_s(config_.port, config_.sysfs_root);
  if (std::isfinite(latency) && config_.bus.timeout_s < 2 * latency + 0.002) {
    const long need = std::lround(std::ceil((2 * latency + 0.002) * 1e3));
    const std::string file = usb_latency_timer_file(config_.port, config_.sysfs_root);
    return fail(Status::Error(Code::kFailed, config_.port + ": the USB adapter's latency timer is " +
                                                 std::to_string(std::lround(latency * 1e3)) + " ms (" + file +
                                                 "), too long for bus.timeout_ms " +
                                                 std::to_string(std::lround(config_.bus.timeout_s * 1e3)) + " in " +
                                                 config_.source + ": set the timer to 1 ms (echo 1 > " + file +
                                                 ", or the udev rule in docs/lab-guide.md) or raise bus.timeout_ms to " +
                                                 std::to_string(need)));
  }
  BusSettings bus = config_.bus;
  bus.baud = config_.baud;
  bus_ = std::make_unique<Bus>(port_.get(), model_->protocol, bus);
  // Every servo must answer a ping, be the configured model and report no hardware error.
  int answered = 0;
  std::string missing;
  for (std::uint8_t id : all_ids()) {
    std::uint16_t number = 0;
    const Status st = bus_->ping(id, &number);
    if (st.code == Code::kTimeout) {
      missing += (missing.empty() ? "" : ", ") + servo_name(id);
      continue;
    }
    ++answered;
    if (!st.ok() && st.code != Code::kHardwareError) return fail(st);
    if (number != model_->model_number)
      return fail(Status::Error(Code::kFailed, config_.port + ": " + servo_name(id) + " is model number " + std::to_string(number) +
                                                   ", but " + config_.source + " says " + model_->name + " (" +
                                                   std::to_string(model_->model_number) + ")"));
    if (model_->protocol == Protocol::k2) {
      Bytes e;
      const Status s2 = bus_->read(id, model_->hardware_error_status.address, 1, &e);
      if (s2.code == Code::kTimeout || s2.code == Code::kFailed) return fail(s2);
      if (e[0])
        return fail(Status::Error(Code::kHardwareError, config_.port + ": " + servo_name(id) + " reports " + hardware_error_bits(e[0]) +
                                                            " (Hardware Error Status " + std::to_string(e[0]) +
                                                            "): check the load and supply, then power-cycle it"));
    } else if (st.code == Code::kHardwareError) {
      return fail(Status::Error(Code::kHardwareError, st.message));
    }
  }
  if (!answered)
    return fail(Status::Error(Code::kFailed, config_.port + ": no servo answered at " + std::to_string(config_.baud) +
                                                 " baud: check the 12 V supply, the wiring, and that the servos' baud is " +
                                                 std::to_string(config_.baud) + " (see docs/lab-guide.md)"));
  if (!missing.empty())
    return fail(Status::Error(Code::kFailed, config_.port + ": " + missing + " did not answer a ping (" + config_.source +
                                                 " lists it; is its ID set?)"));
  // The camera.
  if (!config_.camera.empty() && config_.camera != "none") {
    try {
      intrinsics_ = hal::load_calibration(config_.calibration);
    } catch (const std::invalid_argument& e) {
      return fail(Status::Error(Code::kFailed, std::string("camera calibration: ") + e.what()));
    }
    // A URL and an image sequence (frame_%04d.png) are not files to look for.
    const bool url = config_.camera.find("://") != std::string::npos || config_.camera.find('%') != std::string::npos;
    if (!is_index(config_.camera) && !url && !std::filesystem::exists(config_.camera))
      return fail(Status::Error(Code::kFailed, "camera " + config_.camera + ": no such device or file"));
    capture_ = std::make_unique<cv::VideoCapture>();
    // OpenCV's backends log their own attempts (GStreamer, V4L2) as warnings; the one line
    // that matters is ours.
    const auto level = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
    // A network stream through FFmpeg, with timeouts so that a server that stops answering is
    // found (and the grabber thread ends) rather than waited on forever.
    const bool network = config_.camera.find("://") != std::string::npos;
    const bool opened = is_index(config_.camera) ? capture_->open(std::stoi(config_.camera), cv::CAP_ANY)
                        : network ? capture_->open(config_.camera, cv::CAP_FFMPEG,
                                                   {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, 5000, cv::CAP_PROP_READ_TIMEOUT_MSEC,
                                                    static_cast<int>(kCameraTimeout * 2000)})
                                  : capture_->open(config_.camera, cv::CAP_ANY);
    cv::utils::logging::setLogLevel(level);
    if (!opened) return fail(Status::Error(Code::kFailed, "camera " + config_.camera + ": cannot open it"));
    capture_->set(cv::CAP_PROP_FRAME_WIDTH, intrinsics_.width);
    capture_->set(cv::CAP_PROP_FRAME_HEIGHT, intrinsics_.height);
    if (is_index(config_.camera) || config_.camera.find("://") != std::string::npos) start_grabber();
  }
  configured_ = true;
  return Status::Ok();
}

hal::Status DynamixelHand::fail(const hal::Status& st) {
  if (bus_) bus_->broadcast_torque_off(model_->torque_enable.address);
  if (port_) hal::disarm_emergency_write(port_->native_handle());
  active_ = false;
  return st;
}

hal::Status DynamixelHand::fail_hardware(const hal::Status& st) {
  // Name what the servos report, then leave every servo limp: nothing moves until a person
  // has looked at it.
  std::string detail;
  if (model_->protocol == Protocol::k2) {
    for (std::uint8_t id : all_ids()) {
      Bytes e;
      const Status s2 = bus_->read(id, model_->hardware_error_status.address, 1, &e);
      if ((s2.ok() || s2.code == Code::kHardwareError) && e[0])
        detail += (detail.empty() ? "" : "; ") + servo_name(id) + ": " + hardware_error_bits(e[0]);
    }
  }
  for (std::uint8_t id : all_ids()) bus_->write(id, model_->torque_enable.address, {0});
  bus_->broadcast_torque_off(model_->torque_enable.address);
  hal::disarm_emergency_write(port_->native_handle());
  active_ = false;
  latched_ = Status::Error(Code::kHardwareError, (detail.empty() ? st.message : config_.port + ": " + detail) +
                                                     ": torque is off on every servo; check the load and supply, then "
                                                     "power-cycle the hand");
  return latched_;
}

hal::Status DynamixelHand::activate() {
  if (!configured_) return Status::Error(Code::kNotConfigured, "dynamixel: activate() before configure()");
  if (!latched_.ok()) return latched_;
  const std::uint16_t torque = model_->torque_enable.address;
  auto put = [](std::uint32_t v, int size) {
    Bytes b;
    put_le(&b, v, size);
    return b;
  };
  auto write = [&](std::uint8_t id, const Entry& e, std::uint32_t v) -> Status {
    if (!e.ok()) return Status::Ok();
    return bus_->write(id, e.address, put(v, e.size));
  };
  // EEPROM entries take writes only with torque off.
  for (std::uint8_t id : all_ids())
    if (Status st = bus_->write(id, torque, {0}); !st.ok()) return st.code == Code::kHardwareError ? fail_hardware(st) : fail(st);
  const double cpr = model_->counts_per_rev;
  for (std::uint8_t id : all_ids()) {
    std::int64_t lo = 0, hi = model_->max_count;
    for (const FingerServo& f : config_.fingers)
      if (f.id == id) {
        const std::int64_t a = rad_to_counts(f, 0, cpr), b = rad_to_counts(f, f.max_rad, cpr);
        lo = std::min(a, b);
        hi = std::max(a, b);
      }
    std::vector<Status> sts;
    if (model_->protocol == Protocol::k2) {
      sts.push_back(write(id, model_->operating_mode, 5));  // current-based position: the current limit caps the tendon force
      const std::uint32_t current = static_cast<std::uint32_t>(std::lround(config_.current_limit_ma / 2.69));
      sts.push_back(write(id, model_->current_limit, current));
      sts.push_back(write(id, model_->min_position_limit, static_cast<std::uint32_t>(lo)));
      sts.push_back(write(id, model_->max_position_limit, static_cast<std::uint32_t>(hi)));
      sts.push_back(write(id, model_->goal_current, current));
      const double v = config_.profile_velocity_rpm / model_->velocity_unit_rpm;
      sts.push_back(write(id, model_->profile_velocity, static_cast<std::uint32_t>(std::lround(v))));
    } else {
      sts.push_back(write(id, model_->cw_angle_limit, static_cast<std::uint32_t>(lo)));
      sts.push_back(write(id, model_->ccw_angle_limit, static_cast<std::uint32_t>(hi)));
      sts.push_back(write(id, model_->torque_limit, static_cast<std::uint32_t>(std::lround(config_.torque_limit * 1023))));
      sts.push_back(write(id, model_->moving_speed, static_cast<std::uint32_t>(std::lround(config_.profile_velocity_rpm / model_->velocity_unit_rpm))));
    }
    for (const Status& st : sts)
      if (!st.ok()) return st.code == Code::kHardwareError ? fail_hardware(st) : fail(st);
  }
  // Should a second stop signal end the process before deactivate(), its handler still sends
  // this broadcast torque-off.
  const Bytes off = dynamixel::write(bus_->protocol(), kBroadcastId, torque, {0});
  hal::arm_emergency_write(port_->native_handle(), off.data(), off.size());
  for (std::uint8_t id : all_ids())
    if (Status st = bus_->write(id, torque, {1}); !st.ok()) return st.code == Code::kHardwareError ? fail_hardware(st) : fail(st);
  active_ = true;
  // The abduction to its angle; the fingers hold where torque found them.
  const std::int64_t abd = config_.abduction_zero_count +
                           config_.abduction_direction * std::llround(config_.abduction_hold_deg / 360.0 * cpr);
  if (Status st = write(static_cast<std::uint8_t>(config_.abduction_id), model_->goal_position, static_cast<std::uint32_t>(abd)); !st.ok())
    return st.code == Code::kHardwareError ? fail_hardware(st) : fail(st);
  return Status::Ok();
}

hal::Status DynamixelHand::deactivate() {
  if (!bus_) return Status::Ok();
  // Each servo by name (so a refusal is seen), then a broadcast in case one of those was lost.
  for (std::uint8_t id : all_ids()) bus_->write(id, model_->torque_enable.address, {0});
  bus_->broadcast_torque_off(model_->torque_enable.address);
  hal::disarm_emergency_write(port_->native_handle());
  active_ = false;
  latched_ = Status::Ok();
  return Status::Ok();
}

hal::Status DynamixelHand::read(hal::HandReading* reading, hal::CameraFrame* frame) {
  if (!configured_) return Status::Error(Code::kNotConfigured, "dynamixel: read() before configure()");
  if (!latched_.ok()) return latched_;
  const double started = now();
  const std::vector<std::uint8_t> ids = all_ids();
  const Entry e = model_->present_position;
  // The load entry and the position in one sync read: XM430 Present Current (126) through
  // Present Position (132 to 135); Protocol 1.0 Present Position (36) through Present Load (41).
  const Entry load = model_->present_current.ok() ? model_->present_current : model_->present_load;
  const Entry block = feedback_block(*model_);
  const std::uint16_t first = block.address;
  std::vector<Bytes> data;
  const Status st = bus_->sync_read(ids, block.address, block.size, &data);
  if (st.code == Code::kHardwareError) return fail_hardware(st);
  if (!st.ok()) return st;
  const double cpr = model_->counts_per_rev;
  Eigen::VectorXd u(static_cast<int>(config_.fingers.size()));
  Eigen::VectorXd effort(static_cast<int>(config_.fingers.size()));
  for (std::size_t i = 0; i < config_.fingers.size(); ++i) {
    std::int64_t c = get_le(data[i].data() + (e.address - first), e.size);
    if (e.size == 4) c = static_cast<std::int32_t>(c);
    // Output torque, counter-clockwise positive, then signed so that a tendon pulling against
    // the closing finger reads positive (the finger closes in `direction`).
    const std::uint32_t raw = static_cast<std::uint32_t>(get_le(data[i].data() + (load.address - first), load.size));
    double torque = 0;
    if (model_->present_current.ok()) {
      torque = static_cast<std::int16_t>(raw) * model_->current_unit_a * model_->torque_per_amp;
    } else {
      torque = (raw & 1023) * 1e-3 * model_->stall_torque_nm * ((raw & 1024) ? -1 : 1);
    }
    effort[static_cast<int>(i)] = config_.fingers[i].direction * torque;
    if (c < 0 || c > model_->max_count)
      return Status::Error(Code::kFailed, config_.port + ": " + servo_name(config_.fingers[i].id) + " reports position " +
                                              std::to_string(c) + ", outside 0 to " + std::to_string(model_->max_count) +
                                              " (is it in extended position mode?)");
    u[static_cast<int>(i)] = counts_to_rad(config_.fingers[i], c, cpr);
  }
  reading->positions = u;
  reading->efforts = effort;
  reading->stamp = now();
  ++stats_.reads;
  stats_.read_sum += reading->stamp - started;
  stats_.read_max = std::max(stats_.read_max, reading->stamp - started);
  return frame ? read_frame(frame) : Status::Ok();
}

hal::Status DynamixelHand::check_size(const cv::Mat& img) const {
  if (img.cols == intrinsics_.width && img.rows == intrinsics_.height) return Status::Ok();
  return Status::Error(Code::kFailed, "camera " + config_.camera + ": frames are " + std::to_string(img.cols) + " x " +
                                          std::to_string(img.rows) + ", the calibration is for " +
                                          std::to_string(intrinsics_.width) + " x " + std::to_string(intrinsics_.height));
}

hal::Status DynamixelHand::read_frame(hal::CameraFrame* frame) {
  if (!capture_) return Status::Error(Code::kFailed, "dynamixel: no camera configured (camera: none)");
  if (!grabber_.joinable()) {
    // A file or an image sequence: the next frame.
    cv::Mat img;
    if (!capture_->read(img) || img.empty())
      return Status::Error(Code::kFailed, "camera " + config_.camera + ": no frame (unplugged, or the end of a video file)");
    if (Status st = check_size(img); !st.ok()) return st;
    frame->image = img;
    frame->stamp = now();
    return Status::Ok();
  }
  // A live camera: the newest frame not given before.
  std::unique_lock<std::mutex> lock(frame_mutex_);
  const bool fresh = frame_ready_.wait_for(lock, std::chrono::duration<double>(kCameraTimeout),
                                           [&] { return latest_seq_ > used_seq_ || camera_ended_; });
  if (latest_seq_ <= used_seq_)
    return Status::Error(Code::kFailed, "camera " + config_.camera + ": " +
                                            (camera_ended_ || !fresh ? std::string("the stream ended (unplugged, or its server stopped)")
                                                                     : "no new frame in " + std::to_string(kCameraTimeout) + " s"));
  if (Status st = check_size(latest_); !st.ok()) return st;
  stats_.frames_skipped += latest_seq_ - used_seq_ - 1;
  used_seq_ = latest_seq_;
  frame->image = latest_;  // the grabber writes its next frame into a new buffer
  frame->stamp = latest_arrival_;
  const double age = now() - latest_arrival_;
  ++stats_.frames_used;
  stats_.frame_age_sum += age;
  stats_.frame_age_max = std::max(stats_.frame_age_max, age);
  return Status::Ok();
}

void DynamixelHand::start_grabber() {
  grabbing_ = true;
  camera_ended_ = false;
  latest_seq_ = used_seq_ = 0;
  grabber_ = std::thread([this] { grab_loop(); });
}

void DynamixelHand::stop_grabber() {
  if (!grabber_.joinable()) return;
  grabbing_ = false;
  // A blocking read of a stream returns once the next frame comes or the stream ends; releasing
  // the capture from here would race it, so the thread is let finish its frame.
  grabber_.join();
}

void DynamixelHand::grab_loop() {
  double last = -1;
  const double gap = 1.5 / config_.camera_fps;
  while (grabbing_) {
    cv::Mat img;
    if (!capture_->read(img) || img.empty()) {
      std::lock_guard<std::mutex> lock(frame_mutex_);
      camera_ended_ = true;
      frame_ready_.notify_all();
      return;
    }
    const double t = now();
    std::lock_guard<std::mutex> lock(frame_mutex_);
    latest_ = img;
    latest_arrival_ = t;
    ++latest_seq_;
    ++stats_.frames_received;
    if (last >= 0 && t - last > gap) ++stats_.camera_gaps;
    last = t;
    frame_ready_.notify_all();
  }
}

std::vector<std::pair<std::string, double>> DynamixelHand::counters() const {
  const BusCounters& b = bus_counters();
  std::vector<std::pair<std::string, double>> c = {
      {"bus_transactions", double(b.transactions)}, {"bus_attempts", double(b.attempts)},
      {"bus_failed_attempts", double(b.failed_attempts)}, {"bus_timeouts", double(b.timeouts)},
      {"bus_corrupt", double(b.corrupt)}, {"bus_unexpected", double(b.unexpected)},
      {"bus_failed", double(b.failed)}, {"bus_alerts", double(b.alerts)}, {"bus_status_errors", double(b.status_errors)}};
  auto ms = [](double s) { return std::round(s * 1e5) / 1e2; };
  // Where this backend's stamps (path.csv's time_s) start on the steady clock, s since boot:
  // a twin server's ground truth on the same machine lines up with them.
  c.push_back({"clock_origin_s", std::chrono::duration<double>(t0_.time_since_epoch()).count()});
  c.push_back({"feedback_reads", double(stats_.reads)});
  c.push_back({"feedback_read_ms_mean", stats_.reads ? ms(stats_.read_sum / double(stats_.reads)) : 0});
  c.push_back({"feedback_read_ms_max", ms(stats_.read_max)});
  c.push_back({"control_period_ms_mean", stats_.periods ? ms(stats_.period_sum / double(stats_.periods)) : 0});
  c.push_back({"control_period_ms_max", ms(stats_.period_max)});
  std::lock_guard<std::mutex> lock(frame_mutex_);
  c.push_back({"camera_frames_received", double(stats_.frames_received)});
  c.push_back({"camera_frames_used", double(stats_.frames_used)});
  c.push_back({"camera_frames_skipped", double(stats_.frames_skipped)});
  c.push_back({"camera_gaps", double(stats_.camera_gaps)});
  c.push_back({"camera_frame_age_ms_mean", stats_.frames_used ? ms(stats_.frame_age_sum / double(stats_.frames_used)) : 0});
  c.push_back({"camera_frame_age_ms_max", ms(stats_.frame_age_max)});
  return c;
}

hal::Status DynamixelHand::write(const Eigen::VectorXd& goals) {
  if (!configured_) return Status::Error(Code::kNotConfigured, "dynamixel: write() before configure()");
  if (!latched_.ok()) return latched_;
  if (!active_) return Status::Error(Code::kNotActive, "dynamixel: write() while torque is off (activate() first)");
  if (goals.size() != actuators())
    return Status::Error(Code::kBadInput, "dynamixel: " + std::to_string(goals.size()) + " goals for " + std::to_string(actuators()) + " actuators");
  for (int i = 0; i < goals.size(); ++i)
    if (!std::isfinite(goals[i]))
      return Status::Error(Code::kBadInput, "dynamixel: goal of " + config_.fingers[static_cast<std::size_t>(i)].name + " is not finite");
  const double cpr = model_->counts_per_rev;
  const Entry e = model_->goal_position;
  std::vector<std::pair<std::uint8_t, Bytes>> entries;
  for (std::size_t i = 0; i < config_.fingers.size(); ++i) {
    const FingerServo& f = config_.fingers[i];
    const double u = std::clamp(goals[static_cast<int>(i)], 0.0, f.max_rad);
    Bytes b;
    put_le(&b, static_cast<std::uint32_t>(rad_to_counts(f, u, cpr)), e.size);
    entries.push_back({static_cast<std::uint8_t>(f.id), b});
  }
  const auto sent = std::chrono::steady_clock::now();
  const double t = now();
  if (stats_.last_write >= 0) {
    ++stats_.periods;
    stats_.period_sum += t - stats_.last_write;
    stats_.period_max = std::max(stats_.period_max, t - stats_.last_write);
  }
  stats_.last_write = t;
  const Status st = bus_->sync_write(e.address, e.size, entries);
  // The servos' time to move, as the twin's write() advances one simulated period.
  // A fixed rate: the next write()'s goals one control period after these. The wait ends early
  // by what the caller took from the last wake-up to this write (the feedback read, the
  // tracking, the estimator), smoothed, so that period after period it holds.
  if (st.ok() && control_period_ > 0) {
    if (stats_.last_wake >= 0) {
      const double lead = std::clamp(t - stats_.last_wake, 0.0, control_period_ / 2);
      stats_.lead = stats_.lead < 0 ? lead : 0.8 * stats_.lead + 0.2 * lead;
    }
    const double wait = control_period_ - std::max(stats_.lead, 0.0);
    std::this_thread::sleep_until(sent + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                             std::chrono::duration<double>(wait)));
    stats_.last_wake = now();
  }
  return st;
}

}  // namespace ijpf::dynamixel
