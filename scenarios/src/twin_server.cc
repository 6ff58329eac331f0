#include "ijpf/scenarios/twin_server.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <limits>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "ijpf/dynamixel/emulator.h"
#include "ijpf/filter/rng.h"
#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/backend.h"
#include "ijpf/scenarios/hardware.h"
#include "ijpf/sim/renderer.h"
#include "ijpf/sim/sim_hand.h"
// Last: it brings <resolv.h>, whose _res macro would rewrite Eigen's parameters of that name.
#include <httplib.h>

namespace ijpf::scenarios {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
Clock::duration as_duration(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

// What the physics thread hands the render thread: the scene at one instant.
struct Snapshot {
  std::vector<sim::Drawable> scene;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Clock::time_point taken;
};

// One encoded frame as the stream sends it.
struct Encoded {
  std::shared_ptr<const std::vector<uchar>> jpeg;
  Clock::time_point taken;  // the twin's instant it shows
  std::uint64_t seq = 0;    // 1, 2, ... in the order published
};

}  // namespace

struct TwinServer::Impl {
  TwinServerOptions o;
  Scenario sc;
  dynamixel::HandConfig hw;
  const dynamixel::ServoModel* model = nullptr;
  Backend backend;
  sim::SimHand* hand = nullptr;
  std::unique_ptr<dynamixel::ServoEmulator> emu;
  httplib::Server http;
  int port = 0;
  std::thread http_thread, render_thread;

  // Physics to render: the newest snapshot not yet rendered.
  std::mutex snap_mutex;
  std::condition_variable snap_ready;
  std::optional<Snapshot> pending;
  // Render to the stream: the newest frame.
  mutable std::mutex frame_mutex;
  std::condition_variable frame_ready;
  Encoded latest;
  std::atomic<bool> stopping{false};

  mutable std::mutex stats_mutex;
  TwinServerStats stats;
  double latency_sum = 0;

  void render_loop();
  bool send_next(httplib::DataSink& sink, std::uint64_t* last);
  void publish(Encoded e);
};

TwinServer::TwinServer(const Scenario& scenario, TwinServerOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.o = std::move(options);
  m.sc = scenario;
  resolve_files(&m.sc);
  auto bad = [](const std::string& what) { throw std::invalid_argument("twin-server: " + what); };
  if (!(m.o.speed > 0 && m.o.speed <= 100)) bad("--speed: expected above 0, at most 100");
  if (!(m.o.lockstep_s >= 0 && m.o.lockstep_s <= 10)) bad("--lockstep: expected 0 (off) or the client's control period, at most 10 s");
  if (m.o.lockstep_s > 0 && m.o.speed != 1) bad("--lockstep leaves the wall clock out: --speed has no meaning with it");
  if (!(m.o.camera_fps >= 1 && m.o.camera_fps <= 120)) bad("--camera-fps: expected 1 to 120");
  if (!(m.o.bus_fault_rate >= 0 && m.o.bus_fault_rate <= 1)) bad("--bus-fault-rate: expected 0 to 1");
  if (!(m.o.frame_fault_rate >= 0 && m.o.frame_fault_rate <= 1)) bad("--frame-fault-rate: expected 0 to 1");
  if (m.o.camera_port < 0 || m.o.camera_port > 65535) bad("--camera-port: expected 0 to 65535");
  // The hardware file says which servos, IDs and directions the bus carries; its port and camera
  // are the lab's and are not used here.
  HardwareOverrides none;
  none.port = "twin";
  none.camera = "none";
  m.hw = load_hardware(find_file(m.o.hardware, "--hardware", "ijpf"), none);
  m.model = dynamixel::find_model(m.hw.servo_model);
  if (std::abs(m.model->counts_per_rev - m.sc.servo_ticks_per_rev) > 1e-9)
    throw ScenarioError(m.sc.source + ": servo.ticks_per_rev is " + std::to_string(m.sc.servo_ticks_per_rev) + ", but " +
                        m.hw.source + "'s " + m.model->name + " has " + std::to_string(m.model->counts_per_rev) +
                        " counts per turn: the twin's encoders must be the servos'");

  // The same trial as `--hal sim` with this seed.
  BackendOptions bo;
  bo.hal = "sim";
  m.backend = make_backend(m.sc, bo);
  m.hand = static_cast<sim::SimHand*>(m.backend.hand.get());
  if (m.o.progress) std::fprintf(m.o.progress, "twin-server: %s: grasping %s (seed %llu)\n", m.sc.name.c_str(), m.sc.object.c_str(),
                                 static_cast<unsigned long long>(m.sc.seed));
  if (hal::Status st = m.hand->configure(); !st.ok()) throw std::runtime_error("twin-server: " + st.message);
  if (hal::Status st = m.hand->activate(); !st.ok()) throw std::runtime_error("twin-server: " + st.message);

  // The servos where the grasp left them, in the hardware file's counts.
  dynamixel::EmulatorSettings es;
  es.model = m.hw.servo_model;
  es.baud = m.hw.baud;
  es.link = m.o.link;
  es.seed = m.sc.seed;
  es.fault_rate = m.o.bus_fault_rate;
  es.wire_timing = m.o.wire_timing;
  es.usb_latency_s = m.o.usb_latency_s;
  es.ids = {m.hw.abduction_id};
  const double cpr = m.model->counts_per_rev;
  es.initial_positions[m.hw.abduction_id] =
      static_cast<int>(m.hw.abduction_zero_count + m.hw.abduction_direction * std::llround(m.hw.abduction_hold_deg / 360.0 * cpr));
  for (std::size_t i = 0; i < m.hw.fingers.size(); ++i) {
    const dynamixel::FingerServo& f = m.hw.fingers[i];
    const double u = m.hand->world().servo_present(static_cast<int>(i));
    if (u < 0 || u > f.max_rad)
      throw std::invalid_argument("twin-server: " + m.hw.source + ": the twin's grasp holds the " + f.name + " at u = " +
                                  std::to_string(u) + " rad, outside its range 0 to max_rad " + std::to_string(f.max_rad));
    es.ids.push_back(f.id);
    es.plant_ids.push_back(f.id);
    es.initial_positions[f.id] = static_cast<int>(dynamixel::rad_to_counts(f, u, cpr));
  }
  try {
    m.emu = std::make_unique<dynamixel::ServoEmulator>(es);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("twin-server: ") + e.what());
  }

  // The camera stream.
  m.http.Get("/palm.mjpg", [&m](const httplib::Request&, httplib::Response& res) {
    {
      std::lock_guard<std::mutex> lock(m.stats_mutex);
      ++m.stats.clients;
    }
    auto last = std::make_shared<std::uint64_t>(0);
    res.set_header("Cache-Control", "no-cache");
    res.set_content_provider("multipart/x-mixed-replace; boundary=ijpfframe",
                             [&m, last](std::size_t, httplib::DataSink& sink) { return m.send_next(sink, last.get()); });
  });
  m.http.Get("/", [&m](const httplib::Request&, httplib::Response& res) {
    res.set_content("ijpf twin-server: " + m.sc.name + "; the palm camera is /palm.mjpg\n", "text/plain");
  });
  m.port = m.o.camera_port ? (m.http.bind_to_port("127.0.0.1", m.o.camera_port) ? m.o.camera_port : -1)
                           : m.http.bind_to_any_port("127.0.0.1");
  if (m.port <= 0)
    throw std::runtime_error("twin-server: cannot listen on 127.0.0.1:" + std::to_string(m.o.camera_port) +
                             " (in use? give another --camera-port, or 0 for any free one)");
  if (!m.o.calibration_out.empty()) hal::save_calibration(m.o.calibration_out, m.hand->camera());
}

TwinServer::~TwinServer() {
  Impl& m = *impl_;
  m.stopping = true;
  m.snap_ready.notify_all();
  m.frame_ready.notify_all();
  m.http.stop();
  if (m.http_thread.joinable()) m.http_thread.join();
  if (m.render_thread.joinable()) m.render_thread.join();
  if (m.emu) m.emu->stop();
}

std::string TwinServer::servo_port() const { return impl_->emu->path(); }
std::string TwinServer::camera_url() const { return "http://127.0.0.1:" + std::to_string(impl_->port) + "/palm.mjpg"; }
std::string TwinServer::protocol() const { return impl_->model->protocol == dynamixel::Protocol::k2 ? "2.0" : "1.0"; }

dynamixel::EmulatedServo TwinServer::servo(int id) const { return impl_->emu->servo(id); }

TwinServerStats TwinServer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->stats_mutex);
  TwinServerStats s = impl_->stats;
  const dynamixel::EmulatorCounters c = impl_->emu->counters();
  s.bus_requests = c.requests;
  s.bus_replies = c.replies;
  s.bus_faulted = c.faulted_requests;
  s.frame_latency_ms_mean = s.frames_sent ? impl_->latency_sum / static_cast<double>(s.frames_sent) * 1e3 : 0;
  return s;
}

void TwinServer::Impl::publish(Encoded e) {
  {
    std::lock_guard<std::mutex> lock(frame_mutex);
    e.seq = latest.seq + 1;
    latest = std::move(e);
  }
  frame_ready.notify_all();
}

bool TwinServer::Impl::send_next(httplib::DataSink& sink, std::uint64_t* last) {
  Encoded e;
  {
    std::unique_lock<std::mutex> lock(frame_mutex);
    while (!stopping && latest.seq <= *last) frame_ready.wait_for(lock, std::chrono::milliseconds(100));
    if (stopping) return false;
    e = latest;
  }
  if (*last) {  // frames published while this client was sending the last one
    std::lock_guard<std::mutex> lock(stats_mutex);
    stats.frames_superseded += e.seq - *last - 1;
  }
  *last = e.seq;
  const std::string head = "--ijpfframe\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(e.jpeg->size()) + "\r\n\r\n";
  if (!sink.write(head.data(), head.size()) ||
      !sink.write(reinterpret_cast<const char*>(e.jpeg->data()), e.jpeg->size()) || !sink.write("\r\n", 2))
    return false;  // the client went away
  const double latency = std::chrono::duration<double>(Clock::now() - e.taken).count();
  std::lock_guard<std::mutex> lock(stats_mutex);
  ++stats.frames_sent;
  latency_sum += latency;
  stats.frame_latency_ms_max = std::max(stats.frame_latency_ms_max, latency * 1e3);
  return true;
}

void TwinServer::Impl::render_loop() {
  sim::Renderer renderer(hand->seed());
  filter::Rng faults(sc.seed, 0x63616d657261ULL);  // "camera"
  const std::vector<int> quality = {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality};
  while (true) {
    Snapshot s;
    {
      std::unique_lock<std::mutex> lock(snap_mutex);
      snap_ready.wait(lock, [&] { return stopping || pending.has_value(); });
      if (stopping) return;
      s = std::move(*pending);
      pending.reset();
    }
    const cv::Mat img = renderer.render(s.scene, s.X_WC, hand->camera(), hand->image_effects());
    auto jpeg = std::make_shared<std::vector<uchar>>();
    cv::imencode(".jpg", img, *jpeg, quality);
    const double u = o.frame_fault_rate > 0 ? faults.uniform() : 1.0;  // one draw a frame when faults are on
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      ++stats.frames_rendered;
      if (u < o.frame_fault_rate / 2) ++stats.frames_dropped;
      else if (u < o.frame_fault_rate) ++stats.frames_late;
    }
    if (u < o.frame_fault_rate / 2) continue;  // dropped: never sent
    if (u < o.frame_fault_rate) std::this_thread::sleep_for(as_duration(o.frame_late_s));  // late, and what came meanwhile waits
    publish({jpeg, s.taken, 0});
  }
}

void TwinServer::run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  m.emu->start();
  m.http_thread = std::thread([&m] { m.http.listen_after_bind(); });
  m.render_thread = std::thread([&m] { m.render_loop(); });
  if (m.o.progress)
    std::fprintf(m.o.progress,
                 "twin-server: %s servos (Protocol %s, %d baud) on %s; palm camera at %s (%.0f fps)%s\n"
                 "twin-server: serving in %s; Ctrl-C stops\n",
                 m.model->name.c_str(), protocol().c_str(), m.hw.baud, servo_port().c_str(), camera_url().c_str(), m.o.camera_fps,
                 m.o.calibration_out.empty() ? "" : ("; calibration in " + m.o.calibration_out).c_str(),
                 m.o.speed == 1 ? "real time" : (std::to_string(m.o.speed) + " x real time").c_str());
  sim::SimHand& hand = *m.hand;
  const double dt = hand.world().time_step();
  const double cpr = m.model->counts_per_rev;
  const double counts_per_rad = cpr / (2 * M_PI);
  const int n = static_cast<int>(m.hw.fingers.size());
  Eigen::VectorXd goals = hand.grasp_goals();
  std::vector<std::int64_t> bus_goal(static_cast<std::size_t>(n), -1);
  std::vector<double> last_angle(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) last_angle[static_cast<std::size_t>(i)] = hand.world().servo_angle(i);
  bool released = false;  // a finger servo's torque has been on: the bus drives the twin
  const double sim0 = hand.world().time();
  const double frame_period = 1.0 / m.o.camera_fps;
  double next_frame = sim0;
  std::ofstream truth;
  if (!m.o.truth_csv.empty()) {
    truth.open(m.o.truth_csv);
    if (!truth) throw std::runtime_error("twin-server: " + m.o.truth_csv + ": cannot write the ground truth");
    truth << "steady_s,sim_time_s,true_x_mm,true_y_mm,true_z_mm\n";
  }
  const Clock::time_point t0 = Clock::now();
  Clock::time_point next_report = t0 + std::chrono::seconds(10);
  const int lockstep_steps = m.o.lockstep_s > 0 ? std::max(1, static_cast<int>(std::lround(m.o.lockstep_s / dt))) : 0;
  int budget = 0;                 // lockstep: physics steps left for the last goal packet
  std::uint64_t goal_packets = 0;  // lockstep: the first finger's goal writes taken
  Clock::time_point next_still_frame = t0;
  while (!stop && !hal::stop_requested()) {
    if (lockstep_steps > 0 && budget == 0) {
      const std::uint64_t w = m.emu->servo(m.hw.fingers.front().id).goal_writes;
      if (w > goal_packets) {
        goal_packets = w;
        budget = lockstep_steps;
      } else {
        // Stopped: the camera goes on showing the still twin.
        if (Clock::now() >= next_still_frame) {
          next_still_frame = Clock::now() + as_duration(frame_period);
          next_frame = hand.world().time();
        } else {
          std::this_thread::sleep_for(std::chrono::microseconds(200));
          continue;
        }
      }
    }
    const double target = sim0 + m.o.speed * seconds_since(t0);
    const double now_sim = hand.world().time();
    if (lockstep_steps == 0 && now_sim >= target) {
      std::this_thread::sleep_until(t0 + as_duration((now_sim + dt - sim0) / m.o.speed));
      continue;
    }
    if (lockstep_steps == 0) {
      std::lock_guard<std::mutex> lock(m.stats_mutex);
      m.stats.max_lag_s = std::max(m.stats.max_lag_s, target - now_sim);
    }
    // The bus's goals into the twin, only when they change (SimHand judges the deadband on a
    // change too; this spares set_goals on every physics step).
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const dynamixel::FingerServo& f = m.hw.fingers[static_cast<std::size_t>(i)];
      const dynamixel::EmulatedServo s = m.emu->servo(f.id);
      if (!s.torque) continue;  // the spool stays where it is
      released = true;
      if (s.goal == bus_goal[static_cast<std::size_t>(i)]) continue;
      bus_goal[static_cast<std::size_t>(i)] = s.goal;
      goals[i] = dynamixel::counts_to_rad(f, s.goal, cpr);
      changed = true;
    }
    if (changed && released) {
      if (hal::Status st = hand.set_goals(goals); !st.ok()) throw std::runtime_error("twin-server: " + st.message);
    }
    if (budget > 0 || lockstep_steps == 0) hand.advance(1);
    if (budget > 0 && --budget == 0) next_frame = hand.world().time();  // the frame of where it stopped
    // The twin's shafts back to the bus.
    for (int i = 0; i < n; ++i) {
      const dynamixel::FingerServo& f = m.hw.fingers[static_cast<std::size_t>(i)];
      const double angle = hand.world().servo_angle(i);
      const double velocity = f.direction * (angle - last_angle[static_cast<std::size_t>(i)]) / dt * counts_per_rad;
      last_angle[static_cast<std::size_t>(i)] = angle;
      // The tendon pulls against the closing servo: output torque in the closing direction.
      const double load = f.direction * hand.world().model().tendons[static_cast<std::size_t>(i)].spool_radius *
                          hand.world().tendon_tension(i);
      m.emu->set_plant_state(f.id, static_cast<double>(f.open_count) + f.direction * angle * counts_per_rad, velocity, load);
    }
    if (hand.world().time() + 1e-9 >= next_frame) {
      next_frame = lockstep_steps > 0 ? std::numeric_limits<double>::infinity() : next_frame + frame_period;
      Snapshot s{sim::twin_scene(hand.world(), false), sim::palm_camera_pose(hand.world()), Clock::now()};
      if (truth.is_open()) {
        const Eigen::Vector3d p = 1e3 * hand.true_pom_in_camera().translation();
        char line[160];
        std::snprintf(line, sizeof line, "%.6f,%.4f,%.4f,%.4f,%.4f\n",
                      std::chrono::duration<double>(s.taken.time_since_epoch()).count(), hand.world().time(), p.x(), p.y(), p.z());
        truth << line;
      }
      {
        std::lock_guard<std::mutex> lock(m.snap_mutex);
        if (m.pending) {
          std::lock_guard<std::mutex> l2(m.stats_mutex);
          ++m.stats.frames_superseded;  // the renderer had not taken the last one
        }
        m.pending = std::move(s);
      }
      m.snap_ready.notify_one();
    }
    if (m.o.progress && Clock::now() >= next_report) {
      next_report += std::chrono::seconds(10);
      const TwinServerStats st = stats();
      std::fprintf(m.o.progress, "twin-server: %.0f s simulated in %.0f s; %llu frames sent; %llu bus requests (%llu faulted)\n",
                   hand.world().time() - sim0, seconds_since(t0), static_cast<unsigned long long>(st.frames_sent),
                   static_cast<unsigned long long>(st.bus_requests), static_cast<unsigned long long>(st.bus_faulted));
    }
  }
  std::lock_guard<std::mutex> lock(m.stats_mutex);
  m.stats.sim_time_s = hand.world().time() - sim0;
  m.stats.wall_time_s = seconds_since(t0);
  for (const dynamixel::FingerServo& f : m.hw.fingers) m.stats.torque_on += m.emu->servo(f.id).torque_on_count;
}

}  // namespace ijpf::scenarios
