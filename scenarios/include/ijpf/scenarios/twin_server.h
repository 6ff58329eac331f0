// The twin behind a real servo bus and a real camera stream, for rehearsing a lab session with
// the Dynamixel backend (`ijpf twin-server`, docs/lab-guide.md section 9). It grasps the
// scenario's object on the twin as `--hal sim` does (the same trial for the same seed), then
// serves, paced to the wall clock:
// - the hand's servos on a pseudo-terminal, in the protocol of the hardware file's servo model
//   (an XM430 file: Protocol 2.0; MX-28: 1.0), with the hardware file's IDs: the abduction servo
//   an emulated servo held where the file says, the three finger servos moved by the twin. Goal
//   Position written over the bus drives the twin's servos (through the file's directions and
//   open counts, u = direction * (count - open_count) * 2 pi / counts per turn); Present
//   Position, Velocity, Current (or Load) and Moving are the twin's. With torque off the twin's
//   spools stay where they are (the gear train is not back-driven by the tendons in the twin);
//   until the first torque-on they hold the grasp, as a person holds the object while the
//   controller starts.
// - the palm camera as MJPEG over HTTP on the loopback interface (multipart/x-mixed-replace,
//   what network cameras serve and OpenCV's FFmpeg backend opens by URL), rendered at the
//   camera's frame rate from the twin's state at that instant, and the intrinsics as an OpenCV
//   calibration file.
// Faults for rehearsing bad days: the servo emulator's (a fraction of bus answers corrupted,
// dropped or late) and the camera's (a fraction of frames dropped or sent late).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "ijpf/dynamixel/emulator.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {

struct TwinServerOptions {
  std::string hardware = "hal/config/model_o_xm430.yaml";  // servo model, baud, IDs, directions, open counts
  std::string link;                 // a symlink to the pty (e.g. /tmp/model_o); "" for none
  int camera_port = 0;              // TCP port on 127.0.0.1; 0 picks a free one
  std::string calibration_out;      // where the intrinsics are written; "" for none
  double camera_fps = 30;           // frames/s
  int jpeg_quality = 95;
  double speed = 1.0;               // simulated seconds per wall second (1: real time)
  // A diagnostic, not a hand: when > 0, physics does not follow the wall clock but advances this
  // many simulated seconds per goal packet (the client's control period), then stops, and the
  // camera shows the stopped twin. The client then sees the world as `--hal sim` does.
  double lockstep_s = 0;
  bool wire_timing = true;          // replies when a real bus and USB adapter would give them
  double usb_latency_s = 0.001;     // the adapter's latency timer (ROBOTIS's recommended 1 ms)
  double bus_fault_rate = 0;        // per request that asks for replies
  double frame_fault_rate = 0;      // per frame: half of these dropped, half sent late
  double frame_late_s = 0.1;        // how late a late frame is
  // Ground truth for a rehearsal's analysis: at each camera frame, the steady clock (s since
  // boot, the clock a client on this machine stamps with), the simulated time and the POM's
  // true position in the camera frame (mm), as CSV. "" for none.
  std::string truth_csv;
  std::FILE* progress = nullptr;    // a line on start and every 10 s
};

struct TwinServerStats {
  double sim_time_s = 0, wall_time_s = 0;
  double max_lag_s = 0;             // how far physics fell behind the wall clock (times speed)
  std::uint64_t frames_rendered = 0, frames_sent = 0, frames_dropped = 0, frames_late = 0;
  std::uint64_t frames_superseded = 0;  // rendered but replaced by a newer one before a client took it
  double frame_latency_ms_mean = 0, frame_latency_ms_max = 0;  // the twin's instant to the frame's last byte written
  int clients = 0;
  std::uint64_t bus_requests = 0, bus_replies = 0, bus_faulted = 0;
  std::uint64_t torque_on = 0;      // finger servos' torque-on events
};

class TwinServer {
 public:
  // Grasps the object (progress on `options.progress`), opens the pty and the camera's port,
  // writes the calibration file. Throws ScenarioError or std::invalid_argument for bad input
  // (naming the file), std::runtime_error when the twin cannot grasp or a port cannot be opened.
  TwinServer(const Scenario& scenario, TwinServerOptions options);
  ~TwinServer();
  TwinServer(const TwinServer&) = delete;
  TwinServer& operator=(const TwinServer&) = delete;

  std::string servo_port() const;    // the pty's slave (the link if there is one)
  std::string camera_url() const;    // http://127.0.0.1:PORT/palm.mjpg
  std::string protocol() const;      // "2.0" or "1.0"

  // Serves until `stop` is set (or the process gets a stop signal).
  void run(const std::atomic<bool>& stop);
  TwinServerStats stats() const;
  // One servo as the bus sees it (its goal, torque, and the present position in the last intact
  // reply it sent), for tests.
  dynamixel::EmulatedServo servo(int id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ijpf::scenarios
