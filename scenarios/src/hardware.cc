#include "ijpf/scenarios/hardware.h"

#include <algorithm>
#include <filesystem>

#include "ijpf/dynamixel/serial_port.h"
#include "yaml_reader.h"

namespace ijpf::scenarios {

dynamixel::HandConfig load_hardware(const std::string& path, const HardwareOverrides& o) {
  const YAML::Node root = load_yaml(path, "hardware file");
  const Reader r{path};
  if (!root.IsMap()) r.fail("", "a hardware file is a map of keys");
  dynamixel::HandConfig c;
  c.source = path;
  bool have_fingers = false, have_port = false, have_limits = false, have_camera = false;
  section(r, root, "", {
      {"servo_model", [&](auto& n, auto& k) { c.servo_model = r.one_of(n, k, {"XM430-W350", "MX-28", "RX-28"}); }},
      {"port", [&](auto& n, auto& k) { c.port = r.text(n, k); have_port = true; }},
      {"baud", [&](auto& n, auto& k) { c.baud = r.integer(n, k, 9600, 4000000); }},
      {"bus", [&](auto& n, auto& k) {
         section(r, n, k, {{"timeout_ms", [&](auto& m, auto& q) { c.bus.timeout_s = 1e-3 * r.number(m, q, 1, 1000); }},
                           {"retries", [&](auto& m, auto& q) { c.bus.retries = r.integer(m, q, 0, 10); }}});
       }},
      {"abduction", [&](auto& n, auto& k) {
         section(r, n, k, {{"id", [&](auto& m, auto& q) { c.abduction_id = r.integer(m, q, 0, 252); }},
                           {"direction", [&](auto& m, auto& q) { c.abduction_direction = r.integer(m, q, -1, 1); }},
                           {"zero_count", [&](auto& m, auto& q) { c.abduction_zero_count = r.integer(m, q, 0, 4095); }},
                           {"hold_deg", [&](auto& m, auto& q) { c.abduction_hold_deg = r.number(m, q, 0, 90); }}});
       }},
      {"fingers", [&](auto& n, auto& k) {
         if (!n.IsSequence()) r.fail(k, "expected a list of three servos (thumb, right, left)");
         have_fingers = true;
         for (std::size_t i = 0; i < n.size(); ++i) {
           dynamixel::FingerServo f;
           const std::string fk = k + "[" + std::to_string(i) + "]";
           bool id = false, dir = false, open = false, max = false;
           section(r, n[i], fk, {{"name", [&](auto& m, auto& q) { f.name = r.one_of(m, q, {"thumb", "right", "left"}); }},
                                 {"id", [&](auto& m, auto& q) { f.id = r.integer(m, q, 0, 252); id = true; }},
                                 {"direction", [&](auto& m, auto& q) { f.direction = r.integer(m, q, -1, 1); dir = true; }},
                                 {"open_count", [&](auto& m, auto& q) { f.open_count = r.integer(m, q, 0, 4095); open = true; }},
                                 {"max_rad", [&](auto& m, auto& q) { f.max_rad = r.number(m, q, 0.01, 6.3); max = true; }}});
           if (f.name.empty()) r.fail(fk + ".name", "missing");
           if (!id) r.fail(fk + ".id", "missing");
           if (!dir) r.fail(fk + ".direction", "missing");
           if (!open) r.fail(fk + ".open_count", "missing");
           if (!max) r.fail(fk + ".max_rad", "missing");
           c.fingers.push_back(f);
         }
         // The actuator vector u is (thumb, right, left), the prior's order.
         const char* order[3] = {"thumb", "right", "left"};
         for (std::size_t i = 0; i < c.fingers.size() && i < 3; ++i)
           if (c.fingers[i].name != order[i])
             r.fail(k + "[" + std::to_string(i) + "].name", std::string("expected ") + order[i] + " (the order is thumb, right, left)");
       }},
      {"limits", [&](auto& n, auto& k) {
         have_limits = true;
         section(r, n, k, {{"current_ma", [&](auto& m, auto& q) { c.current_limit_ma = r.number(m, q, 1, 3209); }},
                           {"torque_limit", [&](auto& m, auto& q) { c.torque_limit = r.number(m, q, 0.01, 1); }},
                           {"profile_velocity_rpm", [&](auto& m, auto& q) { c.profile_velocity_rpm = r.number(m, q, 0, 100); }}});
       }},
      {"camera", [&](auto& n, auto& k) {
         have_camera = true;
         section(r, n, k, {{"source", [&](auto& m, auto& q) { c.camera = r.text(m, q); }},
                           {"calibration", [&](auto& m, auto& q) { c.calibration = r.text(m, q); }},
                           {"fps", [&](auto& m, auto& q) { c.camera_fps = r.number(m, q, 1, 1000); }}});
       }},
  });
  if (!have_port && !o.port) r.fail("port", "missing (or give --port)");
  if (!have_fingers) r.fail("fingers", "missing");
  if (!have_limits) r.fail("limits", "missing");
  if (!have_camera && !o.camera) r.fail("camera", "missing (or give --camera none)");
  if (o.port) c.port = *o.port;
  if (o.baud) c.baud = *o.baud;
  if (o.camera) c.camera = *o.camera;
  if (o.calibration) {
    c.calibration = *o.calibration;  // named on the command line: as the user typed it
  } else if (!c.calibration.empty() && std::filesystem::path(c.calibration).is_relative()) {
    // Named in the file: beside it, then in the repository, then from the working directory (the
    // first that exists; none: as written, and the backend says it is missing).
    const std::filesystem::path name(c.calibration);
    for (const std::filesystem::path& p : {std::filesystem::absolute(path).parent_path() / name,
                                           std::filesystem::path(repository_root()) / name, name}) {
      std::error_code ec;
      if (std::filesystem::is_regular_file(p, ec)) {
        c.calibration = p.lexically_normal().string();
        break;
      }
    }
  }
  const auto& bauds = dynamixel::supported_bauds();
  if (std::find(bauds.begin(), bauds.end(), c.baud) == bauds.end())
    throw ScenarioError((o.baud ? std::string("--baud") : path + ": baud") + ": " + std::to_string(c.baud) +
                        " is not a supported rate (" + dynamixel::supported_bauds_text() + ")");
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(e.what());
  }
  return c;
}

}  // namespace ijpf::scenarios
