// The Dynamixel backend against the emulated servo bus, through a real pseudo-terminal: the
// shipped hardware files, the lifecycle, clamping, faults, hardware errors and bad setups.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "ijpf/scenarios/hardware.h"
#include "ijpf/dynamixel/dynamixel_hand.h"
#include "ijpf/dynamixel/emulator.h"
#include "ijpf/dynamixel/serial_port.h"
#include "ijpf/filter/rng.h"
#include "ijpf/sim/sim_hand.h"

namespace ijpf::dynamixel {
namespace {

using Code = hal::Status::Code;
const std::string kXm = std::string(IJPF_SOURCE_DIR) + "/hal/config/model_o_xm430.yaml";
const std::string kMx = std::string(IJPF_SOURCE_DIR) + "/hal/config/model_o_mx28.yaml";
const std::string kRx = std::string(IJPF_SOURCE_DIR) + "/hal/config/model_o_rx28.yaml";
constexpr double kTwoPi = 2 * M_PI;

// Reply timeouts in these tests: the emulator is a thread of this process, so a reply's time
// is the time until the scheduler runs it. 0.2 s is far above that on a loaded machine (two
// cores, both busy); at 20 to 50 ms, a clean reply came late and was refused about once in 15
// runs of the label (issue 14). Faults cost a timeout each, so the tests keep their count small.
constexpr double kTimeout = 0.2;

HandConfig config_for(const std::string& file, const ServoEmulator& emu, double timeout_s = kTimeout, int retries = 0) {
  scenarios::HardwareOverrides o;
  o.port = emu.path();
  o.camera = "none";
  HandConfig c = scenarios::load_hardware(file, o);
  c.bus.timeout_s = timeout_s;
  c.bus.retries = retries;
  return c;
}

// The emulated servos turn against a spring on the horn (N m per rad from where they start).
constexpr double kHornSpring = 2.0;

EmulatorSettings bus_for(const std::string& file) {
  const HandConfig c = scenarios::load_hardware(file, {{"/dev/null"}, {"none"}, {}, {}});
  EmulatorSettings s;
  s.model = c.servo_model;
  s.baud = c.baud;
  s.ids = {c.abduction_id};
  // Fingers a little closed from open, as a hand at rest with its tendons taut.
  for (const FingerServo& f : c.fingers) s.ids.push_back(f.id), s.initial_positions[f.id] = f.open_count + f.direction * 100;
  s.load_nm_per_rad = kHornSpring;
  return s;
}

template <class F>
bool wait_for(F done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

class Lifecycle : public ::testing::TestWithParam<std::string> {};

TEST_P(Lifecycle, ConfigureActivateMoveReadDeactivate) {
  const std::string file = GetParam();
  ServoEmulator emu(bus_for(file));
  emu.start();
  const HandConfig cfg = config_for(file, emu);
  const bool v2 = cfg.servo_model == "XM430-W350";
  // Counts per revolution from the e-manuals: 4096 (XM430, MX-28), 1024 over 300 degrees (RX-28).
  const double cpr = cfg.servo_model == "RX-28" ? 1024 * 360.0 / 300.0 : 4096.0;
  DynamixelHand hand(cfg, 0.0);
  hal::HandReading r;
  EXPECT_EQ(hand.read(&r, nullptr).code, Code::kNotConfigured);
  ASSERT_TRUE(hand.configure().ok());
  for (const auto& s : emu.servos()) EXPECT_FALSE(s.torque) << "configure must not move: servo " << s.id;
  EXPECT_EQ(hand.write(Eigen::Vector3d(0.1, 0.1, 0.1)).code, Code::kNotActive);

  ASSERT_TRUE(hand.activate().ok());
  for (const auto& s : emu.servos()) EXPECT_TRUE(s.torque) << "servo " << s.id;
  // Mode and limits went in with torque off (the emulator refuses EEPROM writes otherwise).
  for (const FingerServo& f : cfg.fingers) {
    const std::int64_t open = f.open_count, closed = f.open_count + f.direction * std::llround(f.max_rad * cpr / kTwoPi);
    if (v2) {
      EXPECT_EQ(emu.register_value(f.id, 11, 1), 5u);  // current-based position
      EXPECT_EQ(emu.register_value(f.id, 38, 2), static_cast<std::uint32_t>(std::lround(cfg.current_limit_ma / 2.69)));
      EXPECT_EQ(emu.register_value(f.id, 52, 4), static_cast<std::uint32_t>(std::min(open, closed)));
      EXPECT_EQ(emu.register_value(f.id, 48, 4), static_cast<std::uint32_t>(std::max(open, closed)));
    } else {
      EXPECT_EQ(emu.register_value(f.id, 6, 2), static_cast<std::uint32_t>(std::min(open, closed)));
      EXPECT_EQ(emu.register_value(f.id, 8, 2), static_cast<std::uint32_t>(std::max(open, closed)));
      EXPECT_EQ(emu.register_value(f.id, 34, 2), static_cast<std::uint32_t>(std::lround(cfg.torque_limit * 1023)));
    }
  }
  // The abduction goes to 45 degrees: 512 counts from its zero (RX-28: 153.6, so 154).
  EXPECT_EQ(emu.servo(cfg.abduction_id).goal, cfg.abduction_zero_count + std::llround(cpr / 8));

  // The start: each finger 100 counts closed from open.
  ASSERT_TRUE(hand.read(&r, nullptr).ok());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.positions[i], 100 * kTwoPi / cpr, 1e-12) << cfg.fingers[i].name;

  // Goals in servo rad become counts; the servos get there at their speed.
  const Eigen::Vector3d goal(0.30, 0.45, 0.60);
  // (A SyncWrite has no reply: the test waits for the emulator to have taken it.)
  auto goal_is = [&](int id, std::int64_t count) { return wait_for([&] { return emu.servo(id).goal == count; }, 2.0); };
  ASSERT_TRUE(hand.write(goal).ok());
  for (int i = 0; i < 3; ++i) {
    const FingerServo& f = cfg.fingers[i];
    EXPECT_TRUE(goal_is(f.id, f.open_count + f.direction * std::llround(goal[i] * cpr / kTwoPi))) << f.name;
  }
  const double half_count = 0.5 * kTwoPi / cpr + 1e-12;  // goals and readings are whole counts
  ASSERT_TRUE(wait_for([&] { return hand.read(&r, nullptr).ok() && (r.positions - goal).cwiseAbs().maxCoeff() <= half_count; }, 5.0))
      << r.positions.transpose();
  // The loads: the horn spring's torque, read from Present Current (XM430: 2.69 mA per count,
  // 4.1 N m at 2.3 A stall) or Present Load (0.1% of the stall torque per count: MX-28 2.5 N m,
  // RX-28 3.7 N m), positive as the finger closes against it, to the register's resolution.
  ASSERT_EQ(r.efforts.size(), 3);
  const double per_count = v2 ? 0.00269 * 4.1 / 2.3 : 1e-3 * (cfg.servo_model == "RX-28" ? 3.7 : 2.5);
  for (int i = 0; i < 3; ++i) {
    // From the position the same read reported (whole counts; the emulated servo may still be
    // within half a count of it): the register's resolution plus that half count.
    const double expected = kHornSpring * (r.positions[i] - 100 * kTwoPi / cpr);
    const double tol = 0.51 * per_count + kHornSpring * half_count;
    EXPECT_NEAR(r.efforts[i], expected, tol) << cfg.fingers[i].name;
    const std::uint32_t raw = v2 ? emu.register_value(cfg.fingers[i].id, 126, 2) : emu.register_value(cfg.fingers[i].id, 40, 2);
    EXPECT_NEAR(static_cast<double>(v2 ? std::abs(static_cast<std::int16_t>(raw)) : (raw & 1023)) * per_count, std::abs(expected), tol)
        << cfg.fingers[i].name << ": register " << raw;
  }

  // Clamped to [0, max_rad]; NaN refused and nothing sent.
  ASSERT_TRUE(hand.write(Eigen::Vector3d(100.0, -1.0, 0.6)).ok());
  const FingerServo& thumb = cfg.fingers[0];
  EXPECT_TRUE(goal_is(thumb.id, thumb.open_count + thumb.direction * std::llround(thumb.max_rad * cpr / kTwoPi)));
  EXPECT_TRUE(goal_is(cfg.fingers[1].id, cfg.fingers[1].open_count));
  const std::int64_t before = emu.servo(cfg.fingers[2].id).goal;
  EXPECT_EQ(hand.write(Eigen::Vector3d(0.1, NAN, 0.1)).code, Code::kBadInput);
  EXPECT_EQ(hand.write(Eigen::Vector2d(0.1, 0.1)).code, Code::kBadInput);
  ASSERT_TRUE(hand.read(&r, nullptr).ok());  // a round trip: anything sent before it was taken
  EXPECT_EQ(emu.servo(cfg.fingers[2].id).goal, before);

  ASSERT_TRUE(hand.deactivate().ok());
  for (const auto& s : emu.servos()) EXPECT_FALSE(s.torque) << "servo " << s.id;
  EXPECT_TRUE(hand.deactivate().ok());  // twice is fine
}

INSTANTIATE_TEST_SUITE_P(ShippedHardwareFiles, Lifecycle, ::testing::Values(kXm, kMx, kRx), [](const auto& info) {
  return info.param == kXm ? "xm430_protocol2" : info.param == kMx ? "mx28_protocol1" : "rx28_protocol1";
});

TEST(Faults, FourThousandCyclesWithOnePercentFaults) {
  // Every read either gives exactly the positions the servos sent, or a status; every injected
  // fault shows up as a failed read; the loop goes on.
  EmulatorSettings es = bus_for(kXm);
  es.seed = 2026;
  es.late_s = 1.5 * kTimeout;  // the reply comes after the backend has given up on it
  ServoEmulator emu(es);
  emu.start();
  const HandConfig cfg = config_for(kXm, emu, kTimeout, 0);
  DynamixelHand hand(cfg, 0.0);
  ASSERT_TRUE(hand.configure().ok());
  ASSERT_TRUE(hand.activate().ok());
  emu.set_fault_rate(0.01);
  int failed = 0, faulted = 0, mismatched = 0, wrong = 0;
  hal::HandReading r;
  for (int cycle = 0; cycle < 4000; ++cycle) {
    const auto f0 = emu.counters().faulted_requests;
    const hal::Status st = hand.read(&r, nullptr);
    const bool was_faulted = emu.counters().faulted_requests > f0;
    faulted += was_faulted;
    if (st.ok()) {
      for (int i = 0; i < 3; ++i) {
        const FingerServo& f = cfg.fingers[i];
        const double sent = f.direction * (emu.servo(f.id).last_reported - f.open_count) * kTwoPi / 4096;
        wrong += r.positions[i] != sent;
      }
    } else {
      ++failed;
      EXPECT_EQ(st.code, Code::kTimeout) << st.message;
      EXPECT_NE(st.message.find(cfg.port), std::string::npos) << st.message;
    }
    mismatched += was_faulted == st.ok();
    const double phase = cycle / 50.0;
    ASSERT_TRUE(hand.write(Eigen::Vector3d(0.2 + 0.02 * std::sin(phase), 0.2 + 0.02 * std::cos(phase), 0.2)).ok());
  }
  const EmulatorCounters ec = emu.counters();
  std::printf("4000 cycles: %d faulted answers (%llu corrupted, %llu dropped, %llu late), %d failed reads\n", faulted,
              static_cast<unsigned long long>(ec.corrupted), static_cast<unsigned long long>(ec.dropped),
              static_cast<unsigned long long>(ec.late), failed);
  EXPECT_EQ(wrong, 0) << "a position that no servo sent was accepted";
  EXPECT_EQ(mismatched, 0) << "a faulted answer accepted, or a clean one refused";
  EXPECT_EQ(failed, faulted);
  EXPECT_GT(faulted, 20);  // about 1% of 4000
  EXPECT_LT(faulted, 60);
  EXPECT_GT(ec.corrupted, 0u);
  EXPECT_GT(ec.dropped, 0u);
  EXPECT_GT(ec.late, 0u);
  EXPECT_EQ(hand.bus_counters().failed, static_cast<std::uint64_t>(failed));
  // Recovered: with the faults gone every read succeeds.
  emu.set_fault_rate(0);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(hand.read(&r, nullptr).ok());
  hand.deactivate();
  for (const auto& s : emu.servos()) EXPECT_FALSE(s.torque);
}

TEST(Faults, RetriesHideOneFaultButCountIt) {
  EmulatorSettings es = bus_for(kXm);
  es.fault_late = false;
  ServoEmulator emu(es);
  emu.start();
  DynamixelHand hand(config_for(kXm, emu, kTimeout, 2), 0.0);
  ASSERT_TRUE(hand.configure().ok());
  ASSERT_TRUE(hand.activate().ok());
  emu.set_fault_rate(0.05);
  hal::HandReading r;
  int failed = 0;
  for (int i = 0; i < 400; ++i) failed += !hand.read(&r, nullptr).ok();
  const auto faulted = emu.counters().faulted_requests;
  EXPECT_GT(faulted, 5u);
  EXPECT_EQ(hand.bus_counters().failed_attempts, faulted);  // every fault counted
  EXPECT_LE(failed, 1);                                     // and almost never surfaced
}

TEST(Faults, HardwareErrorStopsMotionAndLatches) {
  ServoEmulator emu(bus_for(kXm));
  emu.start();
  const HandConfig cfg = config_for(kXm, emu);
  auto owner = std::make_unique<DynamixelHand>(cfg, 0.0);
  DynamixelHand& hand = *owner;
  ASSERT_TRUE(hand.configure().ok());
  ASSERT_TRUE(hand.activate().ok());
  hal::HandReading r;
  ASSERT_TRUE(hand.read(&r, nullptr).ok());
  emu.inject_hardware_error(cfg.fingers[1].id, hw::kOverload);
  const hal::Status st = hand.read(&r, nullptr);
  EXPECT_EQ(st.code, Code::kHardwareError);
  EXPECT_NE(st.message.find("servo 2 (right): overload"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("torque is off"), std::string::npos) << st.message;
  for (const auto& s : emu.servos()) EXPECT_FALSE(s.torque) << "servo " << s.id;
  EXPECT_EQ(hand.write(Eigen::Vector3d(0.1, 0.1, 0.1)).code, Code::kHardwareError);
  // And a servo that already reports the error is named at configure.
  owner.reset();
  const hal::Status c = [&] {
    DynamixelHand h2(cfg, 0.0);
    return h2.configure();
  }();
  EXPECT_EQ(c.code, Code::kHardwareError);
  EXPECT_NE(c.message.find("overload"), std::string::npos) << c.message;
}

// Configure the shipped XM430 file's hand against a bus set up otherwise: its status, and what
// the emulator saw.
struct SetupResult {
  hal::Status status;
  std::string port;
  EmulatorCounters bus;
};
SetupResult configure_against(const EmulatorSettings& es) {
  ServoEmulator emu(es);
  emu.start();
  DynamixelHand hand(config_for(kXm, emu, kTimeout), 0.0);
  SetupResult r{hand.configure(), emu.path(), {}};
  r.bus = emu.counters();
  return r;
}

TEST(Setup, MissingSilentAndMismatchedServosAreNamed) {
  EmulatorSettings no_thumb = bus_for(kXm);
  no_thumb.ids = {1, 2, 3};  // no thumb (4)
  const SetupResult a = configure_against(no_thumb);
  EXPECT_EQ(a.status.code, Code::kFailed);
  EXPECT_NE(a.status.message.find("servo 4 (thumb) did not answer"), std::string::npos) << a.status.message;
  EXPECT_NE(a.status.message.find(a.port), std::string::npos) << a.status.message;

  EmulatorSettings silent = bus_for(kXm);
  silent.silent_ids = {3};
  const SetupResult b = configure_against(silent);
  EXPECT_NE(b.status.message.find("servo 3 (left) did not answer"), std::string::npos) << b.status.message;

  EmulatorSettings fast = bus_for(kXm);
  fast.baud = 1000000;  // the bus is at 1 Mbps, the file says 57600
  const SetupResult c = configure_against(fast);
  EXPECT_EQ(c.status.code, Code::kFailed);
  EXPECT_NE(c.status.message.find("no servo answered at 57600 baud"), std::string::npos) << c.status.message;
  EXPECT_GT(c.bus.mismatched_baud_bytes, 0u);

  // Protocol 1.0 servos, a Protocol 2.0 file.
  EXPECT_EQ(configure_against(bus_for(kMx)).status.code, Code::kFailed);
}

// A USB adapter's latency timer that the reply timeout cannot cover (FTDI's default 16 ms
// against the shipped 20 ms) is refused before any ping, naming the timer, its file and both
// fixes; at 1 ms the same hand configures. The sysfs tree is a copy of the kernel's layout.
TEST(Setup, AnAdapterLatencyTimerLongerThanTheTimeoutIsNamed) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(::testing::TempDir()) / ("ijpf_sysfs_" + std::to_string(getpid()));
  fs::create_directories(root / "bus/usb-serial/devices/ttyUSB7");
  fs::create_directories(root / "dev");
  const fs::path timer = root / "bus/usb-serial/devices/ttyUSB7/latency_timer";
  ServoEmulator emu(bus_for(kXm));
  emu.start();
  fs::create_symlink(emu.path(), root / "dev/ttyUSB7");
  HandConfig cfg = config_for(kXm, emu);
  cfg.port = (root / "dev/ttyUSB7").string();
  cfg.sysfs_root = root.string();
  cfg.bus.timeout_s = 0.02;
  std::ofstream(timer) << "16\n";
  {
    DynamixelHand hand(cfg, 0.0);
    const hal::Status st = hand.configure();
    EXPECT_EQ(st.code, Code::kFailed);
    for (const char* part : {"latency timer is 16 ms", "latency_timer", "set the timer to 1 ms", "bus.timeout_ms to 34"})
      EXPECT_NE(st.message.find(part), std::string::npos) << part << ": " << st.message;
    EXPECT_EQ(emu.counters().requests, 0u);  // refused before a ping
  }
  std::ofstream(timer) << "1\n";
  {
    DynamixelHand hand(cfg, 0.0);
    EXPECT_TRUE(hand.configure().ok());
  }
  // No adapter behind the port (the pty itself): nothing to check.
  EXPECT_TRUE(std::isnan(usb_latency_timer_s(emu.path(), root.string())));
  fs::remove_all(root);
}

TEST(Setup, PortErrorsNameThePort) {
  HandConfig c = scenarios::load_hardware(kXm, {{"/dev/ttyUSB_no_such_port"}, {"none"}, {}, {}});
  DynamixelHand hand(c, 0.0);
  const hal::Status st = hand.configure();
  EXPECT_EQ(st.code, Code::kFailed);
  EXPECT_EQ(st.message.rfind("/dev/ttyUSB_no_such_port: no such serial port", 0), 0u) << st.message;
  // Exclusive: a second program on the same bus is refused.
  ServoEmulator emu(bus_for(kXm));
  SerialPort first(emu.path(), 57600);
  try {
    SerialPort second(emu.path(), 57600);
    ADD_FAILURE() << "a second open of the port succeeded";
  } catch (const SerialError& e) {
    EXPECT_NE(std::string(e.what()).find("busy"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SerialPort(emu.path(), 12345), SerialError);
  try {
    scenarios::load_hardware(kXm, {{"/dev/x"}, {"none"}, {}, {12345}});
    ADD_FAILURE();
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("--baud: 12345 is not a supported rate"), std::string::npos) << e.what();
  }
}

TEST(Setup, BadHardwareFilesNameTheKey) {
  const auto dir = std::filesystem::temp_directory_path() / ("ijpf_hw_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ifstream in(kXm);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& key) {
    const std::string text = good.substr(0, good.find(from)) + to + good.substr(good.find(from) + from.size());
    ASSERT_NE(good.find(from), std::string::npos) << from;
    const std::string path = (dir / "hw.yaml").string();
    std::ofstream(path) << text;
    try {
      scenarios::load_hardware(path);
      ADD_FAILURE() << "accepted: " << to;
    } catch (const scenarios::ScenarioError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": " + key, 0), 0u) << e.what();
    }
  };
  expect_error("baud: 57600", "baud: fast", "baud");
  expect_error("{name: right, id: 2,", "{name: right, id: 4,", "fingers[1].id");
  expect_error("direction: -1,", "direction: 0,", "fingers[2].direction");
  expect_error("max_rad: 3.83", "max_rad: 6.0", "fingers[2].max_rad");
  expect_error("{name: thumb, id: 4, direction: 1, open_count: 1106, max_rad: 3.21}", "{name: thumb, id: 4, direction: 1, max_rad: 3.21}",
               "fingers[0].open_count");
  expect_error("current_ma: 700", "current_mA: 700", "limits.current_mA");
  expect_error("servo_model: XM430-W350", "servo_model: AX-12", "servo_model");
  expect_error("  calibration: hal/config/c920_640x480_nominal.yaml", "", "camera.calibration");
  try {
    scenarios::load_hardware((dir / "none.yaml").string());
    ADD_FAILURE();
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open the hardware file"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

// --- The command line: two processes, the emulator checks the torque -----------------------

struct Child {
  pid_t pid = -1;
  int wait() {
    int status = 0;
    ::waitpid(pid, &status, 0);
    pid = -1;
    // Killed by a signal (no handler ran): 256 + the signal, which no exit status can be, so
    // a test that expects 130 from a handler cannot pass on a process SIGINT merely killed.
    return WIFEXITED(status) ? WEXITSTATUS(status) : 256 + WTERMSIG(status);
  }
};

Child spawn(const std::vector<std::string>& args, const std::string& log) {
  Child c;
  c.pid = ::fork();
  if (c.pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::chdir(IJPF_SOURCE_DIR);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  return c;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  nlohmann::json j;
  try {
    in >> j;
  } catch (...) {
  }
  return j;
}

TEST(CommandLine, TorqueIsOffAfterSigint) {
  const auto dir = std::filesystem::temp_directory_path() / ("ijpf_sigint_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string link = (dir / "bus").string(), state = (dir / "state.json").string();
  Child emu = spawn({IJPF_BINARY, "servo-emulator", "--link", link, "--state", state}, (dir / "emu.log").string());
  ASSERT_TRUE(wait_for([&] { return std::filesystem::exists(link) && std::filesystem::exists(state); }, 10)) << "no emulator";
  Child check = spawn({IJPF_BINARY, "servo-check", "--port", link, "--cycles", "0", "--period", "0.01"}, (dir / "check.log").string());
  auto all_torque = [&](bool on) {
    const nlohmann::json j = read_json(state);
    if (!j.contains("servos")) return false;
    for (const auto& s : j["servos"])
      if (s["torque"].get<bool>() != on) return false;
    return true;
  };
  ASSERT_TRUE(wait_for([&] { return all_torque(true); }, 10)) << "torque never came on";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(check.pid, SIGINT);
  EXPECT_EQ(check.wait(), 130);
  EXPECT_TRUE(wait_for([&] { return all_torque(false); }, 5)) << read_json(state).dump();
  ::kill(emu.pid, SIGTERM);
  EXPECT_EQ(emu.wait(), 0);
  const nlohmann::json j = read_json(state);
  for (const auto& s : j["servos"]) EXPECT_FALSE(s["torque"].get<bool>()) << s.dump();
  std::filesystem::remove_all(dir);
}

TEST(CommandLine, SetupErrorsAreOneLineWithExitCode2) {
  const auto dir = std::filesystem::temp_directory_path() / ("ijpf_errs_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto run = [&](const std::vector<std::string>& args, std::string* out) {
    const std::string log = (dir / "out.log").string();
    Child c = spawn(args, log);
    const int rc = c.wait();
    std::ifstream in(log);
    *out = std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return rc;
  };
  std::string out;
  EXPECT_EQ(run({IJPF_BINARY, "servo-check", "--port", "/dev/ttyUSB_missing"}, &out), 2);
  EXPECT_NE(out.find("/dev/ttyUSB_missing: no such serial port"), std::string::npos) << out;
  EXPECT_EQ(run({IJPF_BINARY, "run", "scenarios/heart_small.yaml", "--hal", "dynamixel", "--port", "/dev/ttyUSB_missing",
                 "--out", (dir / "run").string()},
                &out),
            2);
  EXPECT_NE(out.find("/dev/ttyUSB_missing: no such serial port"), std::string::npos) << out;
  {
    std::ifstream in(kXm);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("retries: 2"), 10, "retries: many");
    std::ofstream((dir / "bad.yaml").string()) << text;
  }
  EXPECT_EQ(run({IJPF_BINARY, "servo-check", "--hardware", (dir / "bad.yaml").string()}, &out), 2);
  EXPECT_NE(out.find((dir / "bad.yaml").string() + ": bus.retries: expected a number"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_EQ(run({IJPF_BINARY, "servo-check", "--port", "/dev/null", "--baud", "12345"}, &out), 2);
  EXPECT_NE(out.find("12345 is not a supported rate"), std::string::npos) << out;
  // A bus without servo 4.
  EmulatorSettings es = bus_for(kXm);
  es.ids = {1, 2, 3};
  ServoEmulator three(es);
  three.start();
  EXPECT_EQ(run({IJPF_BINARY, "servo-check", "--port", three.path()}, &out), 2);
  EXPECT_NE(out.find("servo 4 (thumb) did not answer a ping"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 2) << out;  // the header line and the error line
  std::filesystem::remove_all(dir);
}

// The twin's palm frames of the blue prism under small moves, f_0000.png on: a camera for the
// Dynamixel backend's tests (the frames do not follow the emulated servos).
void write_twin_frames(const std::filesystem::path& dir, int count) {
  std::filesystem::create_directories(dir);
  sim::SimHandSettings hs;
  hs.hand_urdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";
  hs.object_urdf = IJPF_SOURCE_DIR "/urdf/objects/blue_prism.urdf";
  sim::SimHand twin(hs);
  ASSERT_TRUE(twin.configure().ok());
  ASSERT_TRUE(twin.activate().ok());
  hal::HandReading r;
  hal::CameraFrame f;
  ASSERT_TRUE(twin.read(&r, &f).ok());
  const Eigen::VectorXd home = r.positions;
  for (int i = 0; i < count; ++i) {
    ASSERT_TRUE(twin.read(&r, &f).ok());
    char name[64];
    std::snprintf(name, sizeof name, "f_%04d.png", i);
    ASSERT_TRUE(cv::imwrite((dir / name).string(), f.image));
    Eigen::VectorXd g = home;
    g[i % 3] += 0.02 * ((i / 3) % 2 ? 1 : -1);
    ASSERT_TRUE(twin.write(g).ok());
  }
}

TEST(CommandLine, IdentifyRunsThroughTheDynamixelBackend) {
  // The identical loop on the other backend: ijpf identify with --hal dynamixel drives the
  // emulated servos through the pty and reads its camera from files (the twin's palm frames of
  // the scenario's object, so the tracker finds the tag in every one). The frames do not follow
  // the servos, so the estimate means nothing: what is checked is the plumbing, end to end.
  const auto dir = std::filesystem::temp_directory_path() / ("ijpf_e2e_" + std::to_string(::getpid()));
  write_twin_frames(dir / "frames", 80);
  EmulatorSettings es = bus_for(kXm);
  ServoEmulator emu(es);
  emu.start();
  const std::string log = (dir / "identify.log").string();
  Child c = spawn({IJPF_BINARY, "identify", "scenarios/heart_small.yaml", "--hal", "dynamixel", "--port", emu.path(), "--camera",
                   (dir / "frames" / "f_%04d.png").string(), "--calibration", "hal/config/c920_640x480_nominal.yaml", "--set",
                   "control.period_s=0.01", "--out", (dir / "id").string()},
                  log);
  const int rc = c.wait();
  std::ifstream in(log);
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(rc == 0 || rc == 1) << out;  // converged or not: both write jinv.json
  const nlohmann::json j = read_json((dir / "id" / "jinv.json").string());
  ASSERT_TRUE(j.contains("jinv")) << out;
  EXPECT_EQ(j["hal"], "dynamixel");
  EXPECT_GE(j["iterations"].get<int>(), 3);
  // Every servo was turned on, moved and left limp; the exploration reached the bus.
  for (const auto& s : emu.servos()) {
    EXPECT_FALSE(s.torque) << "servo " << s.id;
    EXPECT_GE(s.torque_on_count, 1u) << "servo " << s.id;
  }
  EXPECT_GT(emu.counters().requests, static_cast<std::uint64_t>(2 * j["iterations"].get<int>()));
  std::filesystem::remove_all(dir);
}

std::string text_of(const std::string& file) {
  std::ifstream in(file);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
bool log_has(const std::string& file, const std::string& what, double seconds) {
  return wait_for([&] { return text_of(file).find(what) != std::string::npos; }, seconds);
}
int csv_rows(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  int n = -1;  // the header
  while (std::getline(in, line)) ++n;
  return n;
}

// `ijpf run` on the Dynamixel backend against the emulator, camera from the twin's frames, the
// path run whatever identification made of frames that do not follow the servos: interrupted
// during the path, the camera running out during it, and identification that did not converge
// (issue 14: nothing lost on either backend).
struct DynamixelRun {
  std::filesystem::path dir;
  ServoEmulator emu{bus_for(kXm)};
  explicit DynamixelRun(const std::string& name, int frames)
      : dir(std::filesystem::temp_directory_path() / ("ijpf_" + name + "_" + std::to_string(::getpid()))) {
    write_twin_frames(dir / "frames", frames);
    emu.start();
  }
  ~DynamixelRun() { std::filesystem::remove_all(dir); }
  Child start(std::vector<std::string> extra) {
    std::vector<std::string> args = {IJPF_BINARY, "run", "scenarios/heart_small.yaml", "--hal", "dynamixel", "--port", emu.path(),
                                     "--camera", (dir / "frames" / "f_%04d.png").string(), "--calibration",
                                     "hal/config/c920_640x480_nominal.yaml", "--set", "control.period_s=0.01", "--set",
                                     "filter.max_iterations=2", "--set", "filter.held_out=1", "--out", (dir / "out").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return spawn(args, log());
  }
  std::string log() const { return (dir / "run.log").string(); }
  std::string out(const std::string& f) const { return (dir / "out" / f).string(); }
  void expect_torque_off() {
    for (const auto& sv : emu.servos()) EXPECT_FALSE(sv.torque) << "servo " << sv.id;
  }
};

const std::vector<std::string> kPathAnyway = {"--set", "control.require_converged=false", "--set", "control.abort_mm=100"};

TEST(CommandLine, SigintDuringTheDynamixelPathKeepsWhatWasDone) {
  DynamixelRun run("dxl_sigint", 80);
  Child c = run.start(kPathAnyway);
  ASSERT_TRUE(log_has(run.log(), "path: ", 30)) << text_of(run.log());
  // Some steps (the frames last about a second); how many depends on the machine (two on an
  // AddressSanitizer build with the other core busy), so at least one.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(c.pid, SIGINT);
  EXPECT_EQ(c.wait(), 130) << text_of(run.log());
  const nlohmann::json m = read_json(run.out("metrics.json"));
  EXPECT_EQ(m["stopped"], "SIGINT") << text_of(run.log());
  EXPECT_EQ(m["hal"], "dynamixel");
  const int rows = csv_rows(run.out("path.csv"));
  std::printf("stopped after %d control steps\n", rows);
  EXPECT_GE(rows, 1);
  EXPECT_EQ(m["control_steps"].get<int>(), rows);
  cv::VideoCapture video(run.out("tracking.mp4"));
  EXPECT_TRUE(video.isOpened());
  run.expect_torque_off();
}

TEST(CommandLine, TheCameraEndingDuringThePathKeepsWhatWasDone) {
  DynamixelRun run("dxl_camera_end", 24);  // identification takes 4 of them, the path the rest
  Child c = run.start(kPathAnyway);
  EXPECT_EQ(c.wait(), 1) << text_of(run.log());
  const nlohmann::json m = read_json(run.out("metrics.json"));
  ASSERT_TRUE(m["stopped"].is_string()) << text_of(run.log());
  EXPECT_NE(m["stopped"].get<std::string>().find("no frame (unplugged, or the end of a video file)"), std::string::npos) << m.dump();
  EXPECT_GT(csv_rows(run.out("path.csv")), 5);
  EXPECT_TRUE(cv::VideoCapture(run.out("tracking.mp4")).isOpened());
  EXPECT_NE(text_of(run.log()).find("no frame"), std::string::npos);
  run.expect_torque_off();
}

TEST(CommandLine, NoPathOnHardwareWithoutAConvergedEstimate) {
  DynamixelRun run("dxl_unconverged", 20);
  Child c = run.start({});  // two moves can never pass a convergence test over three
  EXPECT_EQ(c.wait(), 1) << text_of(run.log());
  const nlohmann::json m = read_json(run.out("metrics.json"));
  EXPECT_FALSE(m["identification"]["converged"].get<bool>());
  EXPECT_NE(m["stopped"].get<std::string>().find("did not converge"), std::string::npos) << m.dump();
  EXPECT_EQ(m["control_steps"], 0);
  EXPECT_EQ(csv_rows(run.out("path.csv")), 0);
  EXPECT_FALSE(std::filesystem::exists(run.out("tracking.mp4")));
  run.expect_torque_off();
}

// A second signal exits at once, and the handler still sends the broadcast torque-off.
TEST(CommandLine, TwoSignalsExitAtOnceWithTorqueOff) {
  DynamixelRun run("dxl_twice", 40);
  Child c = run.start({"--set", "filter.max_iterations=30", "--set", "control.period_s=0.2"});
  ASSERT_TRUE(log_has(run.log(), "move 1:", 30)) << text_of(run.log());
  // Two different signals, so the kernel cannot merge them into one pending signal (two
  // SIGINTs can arrive as one, and the run then stops the ordinary way, torque off and all).
  // Which is handled first is the kernel's choice (each may go to another thread); the exit
  // status is 128 + the second.
  ::kill(c.pid, SIGINT);
  ::kill(c.pid, SIGTERM);
  const int rc = c.wait();
  EXPECT_TRUE(rc == 130 || rc == 143) << rc << "\n" << text_of(run.log());
  // It exited at once: no outputs were written, and nothing but the handler's broadcast turned
  // the torque off (the emulator keeps torque on when its host goes away).
  EXPECT_FALSE(std::filesystem::exists(run.out("metrics.json")));
  EXPECT_EQ(text_of(run.log()).find("what was done is in"), std::string::npos) << text_of(run.log());
  EXPECT_TRUE(wait_for([&] {
    for (const auto& sv : run.emu.servos())
      if (sv.torque) return false;
    return true;
  }, 2.0));
}

// The emulator killed under servo-check: one line that says the device went away.
TEST(CommandLine, AServoBusThatGoesAwayIsNamed) {
  const auto dir = std::filesystem::temp_directory_path() / ("ijpf_gone_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string link = (dir / "bus").string();
  Child emu = spawn({IJPF_BINARY, "servo-emulator", "--link", link}, (dir / "emu.log").string());
  ASSERT_TRUE(wait_for([&] { return std::filesystem::exists(link); }, 10)) << "no emulator";
  const std::string log = (dir / "check.log").string();
  Child check = spawn({IJPF_BINARY, "servo-check", "--port", link, "--cycles", "1000000", "--period", "0.01"}, log);
  ASSERT_TRUE(log_has(log, "torque on", 10)) << text_of(log);
  ::kill(emu.pid, SIGKILL);
  emu.wait();
  EXPECT_EQ(check.wait(), 1);
  EXPECT_NE(text_of(log).find("the device went away"), std::string::npos) << text_of(log);
  std::filesystem::remove_all(dir);
}


// ---------------------------------------------------------------------------------------------
// The emulated servos against the ROBOTIS e-manual (XM430-W350, MX-28 and RX-28 control tables;
// Protocol 1.0 and 2.0 pages): a raw client on the pty, packets as the SDK would send them.

// Waits of the raw client: a reply the test expects may take long on a loaded machine (the
// emulator is a thread of this process), so it is waited for up to 2 s; a reply that must not
// come is listened for 0.3 s (a servo that does not answer never answers late).
constexpr double kReplyWait = 2.0, kSilenceWait = 0.3;

class RawBus {
 public:
  explicit RawBus(const ServoEmulator& emu, int baud = 57600)
      : port_(emu.path(), baud), protocol_(emu.model().protocol), parser_(protocol_) {}
  Protocol protocol() const { return protocol_; }
  // Sends `packet`; the status packets that come within `timeout_s` (at most `expected`).
  std::vector<Packet> exchange(const Bytes& packet, std::size_t expected = 1, double timeout_s = kReplyWait,
                               Bytes* raw = nullptr) {
    port_.flush();
    parser_.clear();
    port_.write(packet.data(), packet.size());
    std::vector<Packet> out;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::uint8_t buf[1024];
    while (out.size() < expected) {
      const double left = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) break;
      const std::size_t n = port_.read(buf, sizeof buf, left);
      if (raw) raw->insert(raw->end(), buf, buf + n);
      parser_.feed(buf, n);
      while (auto p = parser_.next()) out.push_back(*p);
    }
    return out;
  }
  // The one reply to `packet`; its error byte (Protocol 1.0 keeps it in `instruction`).
  Packet one(const Bytes& packet) {
    const auto r = exchange(packet);
    EXPECT_EQ(r.size(), 1u) << "no reply";
    return r.empty() ? Packet{} : r[0];
  }
  std::uint8_t error(const Packet& p) const { return protocol_ == Protocol::k2 ? p.error : p.instruction; }
  std::int64_t value(std::uint8_t id, std::uint16_t address, int size, bool is_signed = false) {
    const Packet p = one(dynamixel::read(protocol_, id, address, static_cast<std::uint16_t>(size)));
    if (p.params.size() != static_cast<std::size_t>(size)) return -999999;
    const std::uint32_t u = get_le(p.params.data(), size);
    if (!is_signed) return u;
    return size == 2 ? static_cast<std::int16_t>(u) : static_cast<std::int32_t>(u);
  }
  std::uint8_t write_value(std::uint8_t id, std::uint16_t address, std::int64_t v, int size) {
    Bytes d;
    put_le(&d, static_cast<std::uint32_t>(v), size);
    return error(one(dynamixel::write(protocol_, id, address, d)));
  }

 private:
  SerialPort port_;
  Protocol protocol_;
  Parser parser_;
};

EmulatorSettings servos(const std::string& model, std::vector<int> ids = {1}) {
  EmulatorSettings s;
  s.model = model;
  s.ids = std::move(ids);
  return s;
}

TEST(Emulator, FactoryDefaultsAreTheEmanuals) {
  {
    ServoEmulator emu(servos("XM430-W350"));
    emu.start();
    RawBus bus(emu);
    EXPECT_EQ(bus.value(1, 0, 2), 1020);    // Model Number
    EXPECT_EQ(bus.value(1, 9, 1), 250);     // Return Delay Time: 500 us
    EXPECT_EQ(bus.value(1, 11, 1), 3);      // Operating Mode: position
    EXPECT_EQ(bus.value(1, 12, 1), 255);    // Secondary ID: off
    EXPECT_EQ(bus.value(1, 24, 4), 10);     // Moving Threshold
    EXPECT_EQ(bus.value(1, 31, 1), 80);     // Temperature Limit
    EXPECT_EQ(bus.value(1, 32, 2), 160);    // Max Voltage Limit
    EXPECT_EQ(bus.value(1, 34, 2), 95);     // Min Voltage Limit
    EXPECT_EQ(bus.value(1, 36, 2), 885);    // PWM Limit
    EXPECT_EQ(bus.value(1, 38, 2), 1193);   // Current Limit
    EXPECT_EQ(bus.value(1, 44, 4), 200);    // Velocity Limit
    EXPECT_EQ(bus.value(1, 48, 4), 4095);   // Max Position Limit
    EXPECT_EQ(bus.value(1, 63, 1), 52);     // Shutdown
    EXPECT_EQ(bus.value(1, 68, 1), 2);      // Status Return Level
    EXPECT_EQ(bus.value(1, 76, 2), 1920);   // Velocity I Gain
    EXPECT_EQ(bus.value(1, 78, 2), 100);    // Velocity P Gain
    EXPECT_EQ(bus.value(1, 84, 2), 800);    // Position P Gain
    EXPECT_EQ(bus.value(1, 144, 2), 120);   // Present Input Voltage at 12 V
    EXPECT_EQ(bus.value(1, 168, 2), 224);   // Indirect Address 1 -> Indirect Data 1
    EXPECT_EQ(bus.value(1, 632, 2), 661);   // Indirect Address 56 -> Indirect Data 56
    EXPECT_EQ(bus.value(1, 661, 1), 0);     // the table runs to 661
    const Packet past = bus.one(dynamixel::read(Protocol::k2, 1, 661, 2));
    EXPECT_EQ(past.error, 7);  // Access Error, no data
    EXPECT_TRUE(past.params.empty());
  }
  {
    ServoEmulator emu(servos("MX-28"));
    emu.start();
    RawBus bus(emu);
    EXPECT_EQ(bus.value(1, 0, 2), 29);
    EXPECT_EQ(bus.value(1, 5, 1), 250);
    EXPECT_EQ(bus.value(1, 8, 2), 4095);  // CCW Angle Limit
    EXPECT_EQ(bus.value(1, 12, 1), 60);
    EXPECT_EQ(bus.value(1, 13, 1), 160);
    EXPECT_EQ(bus.value(1, 16, 1), 2);
    EXPECT_EQ(bus.value(1, 17, 1), 36);   // Alarm LED: overload and overheating
    EXPECT_EQ(bus.value(1, 18, 1), 36);   // Shutdown
    EXPECT_EQ(bus.value(1, 28, 1), 32);   // P Gain
    EXPECT_EQ(bus.value(1, 48, 2), 0);    // Punch
  }
  {
    ServoEmulator emu(servos("RX-28"));
    emu.start();
    RawBus bus(emu);
    EXPECT_EQ(bus.value(1, 0, 2), 28);
    EXPECT_EQ(bus.value(1, 8, 2), 1023);  // CCW Angle Limit: 300 degrees
    EXPECT_EQ(bus.value(1, 13, 1), 190);  // Highest Limit Voltage
    EXPECT_EQ(bus.value(1, 26, 1), 1);    // CW Compliance Margin
    EXPECT_EQ(bus.value(1, 27, 1), 1);
    EXPECT_EQ(bus.value(1, 28, 1), 32);   // CW Compliance Slope
    EXPECT_EQ(bus.value(1, 29, 1), 32);
    EXPECT_EQ(bus.value(1, 48, 2), 32);   // Punch
  }
}

TEST(Emulator, ReadOnlyItemsGapsAndPartsOfItemsRefuseWrites) {
  ServoEmulator emu(servos("XM430-W350"));
  emu.start();
  RawBus bus(emu);
  EXPECT_EQ(bus.write_value(1, 0, 1, 2), 7);     // Model Number: Access Error
  EXPECT_EQ(bus.value(1, 0, 2), 1020);
  EXPECT_EQ(bus.write_value(1, 70, 0x20, 1), 7);  // Hardware Error Status
  EXPECT_EQ(bus.value(1, 70, 1), 0);
  EXPECT_EQ(bus.write_value(1, 132, 5, 4), 7);   // Present Position
  EXPECT_EQ(bus.write_value(1, 14, 1, 1), 7);    // a gap
  EXPECT_EQ(bus.write_value(1, 116, 5, 2), 5);   // two bytes of the 4-byte Goal Position: Data Length Error
  EXPECT_EQ(bus.write_value(1, 64, 1, 1), 0);    // torque on: the EEPROM is closed
  EXPECT_EQ(bus.write_value(1, 44, 100, 4), 7);
  EXPECT_EQ(bus.value(1, 44, 4), 200);

  ServoEmulator mx(servos("MX-28"));
  mx.start();
  RawBus p1(mx);
  const std::int64_t at = p1.value(1, 36, 2);
  EXPECT_EQ(p1.write_value(1, 36, 100, 2), 0x08);  // Present Position: Range Error
  EXPECT_EQ(p1.value(1, 36, 2), at);
}

TEST(Emulator, ValuesOutOfTheirRangeAreRefused) {
  ServoEmulator emu(servos("XM430-W350"));
  emu.start();
  RawBus bus(emu);
  EXPECT_EQ(bus.write_value(1, 11, 9, 1), 4);   // Operating Mode 9: Data Range Error
  EXPECT_EQ(bus.write_value(1, 11, 2, 1), 4);   // not a mode either
  EXPECT_EQ(bus.value(1, 11, 1), 3);
  EXPECT_EQ(bus.write_value(1, 68, 3, 1), 4);   // Status Return Level 3
  EXPECT_EQ(bus.write_value(1, 32, 200, 2), 4); // Max Voltage Limit above 16 V
  EXPECT_EQ(bus.write_value(1, 11, 16, 1), 0);  // PWM mode is a mode
  EXPECT_EQ(bus.write_value(1, 102, 2000, 2), 6);  // Goal Current above Current Limit: Data Limit Error

  ServoEmulator mx(servos("MX-28"));
  mx.start();
  RawBus p1(mx);
  EXPECT_EQ(p1.write_value(1, 16, 3, 1), 0x08);  // Status Return Level 3: Range Error
  EXPECT_EQ(p1.value(1, 16, 1), 2);
}

TEST(Emulator, PositionLimitsHoldOnlyInPositionMode) {
  ServoEmulator emu(servos("XM430-W350"));
  emu.start();
  RawBus bus(emu);
  EXPECT_EQ(bus.write_value(1, 116, 5000, 4), 6);   // mode 3: beyond Max Position Limit
  EXPECT_EQ(bus.write_value(1, 11, 4, 1), 0);       // extended position: no limits
  EXPECT_EQ(bus.write_value(1, 116, 5000, 4), 0);
  EXPECT_EQ(bus.write_value(1, 116, -200000, 4), 0);
  EXPECT_EQ(bus.value(1, 116, 4, true), -200000);
  EXPECT_EQ(bus.write_value(1, 116, 2000000, 4), 4);  // beyond +-256 turns

  ServoEmulator mx(servos("MX-28"));
  mx.start();
  RawBus p1(mx);
  EXPECT_EQ(p1.write_value(1, 30, 5000, 2), 0x02);  // joint mode, CW 0 to CCW 4095: Angle Limit Error
  EXPECT_EQ(p1.write_value(1, 8, 2000, 2), 0);      // CCW Angle Limit 2000
  EXPECT_EQ(p1.write_value(1, 30, 3000, 2), 0x02);  // beyond it: Angle Limit Error
  EXPECT_EQ(p1.write_value(1, 6, 4095, 2), 0);
  EXPECT_EQ(p1.write_value(1, 8, 4095, 2), 0);      // both 4095: multi-turn
  EXPECT_EQ(p1.write_value(1, 30, 10000, 2), 0);
}

TEST(Emulator, LockHoldsTheEepromUntilPowerOff) {
  ServoEmulator mx(servos("MX-28"));
  mx.start();
  RawBus p1(mx);
  EXPECT_EQ(p1.write_value(1, 47, 1, 1), 0);
  EXPECT_EQ(p1.write_value(1, 6, 100, 2), 0x08);  // CW Angle Limit (EEPROM): refused
  EXPECT_EQ(p1.value(1, 6, 2), 0);
  EXPECT_EQ(p1.write_value(1, 25, 1, 1), 0);      // LED (RAM): still taken
  EXPECT_EQ(p1.write_value(1, 47, 0, 1), 0x08);   // no way back but power
  EXPECT_EQ(p1.value(1, 47, 1), 1);

  ServoEmulator rx(servos("RX-28"));
  rx.start();
  RawBus r1(rx);
  EXPECT_EQ(r1.write_value(1, 47, 1, 1), 0);
  EXPECT_EQ(r1.write_value(1, 48, 40, 2), 0x08);  // Punch after Lock: the manual's example 20
  EXPECT_EQ(r1.write_value(1, 34, 500, 2), 0);    // Torque Limit is in 24 to 35
}

TEST(Emulator, ANewIdAnswersAtOnceAndTheWriteIsAnsweredFromTheOld) {
  for (const char* model : {"XM430-W350", "MX-28"}) {
    SCOPED_TRACE(model);
    ServoEmulator emu(servos(model, {7}));
    emu.start();
    RawBus bus(emu);
    const bool v2 = bus.protocol() == Protocol::k2;
    const Packet w = bus.one(dynamixel::write(bus.protocol(), 7, v2 ? 7 : 3, {9}));
    EXPECT_EQ(w.id, 7);
    EXPECT_EQ(bus.error(w), 0);
    EXPECT_EQ(bus.exchange(ping(bus.protocol(), 9)).size(), 1u);
    EXPECT_TRUE(bus.exchange(ping(bus.protocol(), 7), 1, kSilenceWait).empty());
  }
}

TEST(Emulator, StatusReturnLevelChoosesWhatIsAnswered) {
  for (const char* model : {"XM430-W350", "MX-28"}) {
    SCOPED_TRACE(model);
    ServoEmulator emu(servos(model));
    emu.start();
    RawBus bus(emu);
    const Protocol pr = bus.protocol();
    const std::uint16_t srl = pr == Protocol::k2 ? 68 : 16, led = pr == Protocol::k2 ? 65 : 25;
    EXPECT_EQ(bus.exchange(dynamixel::write(pr, 1, srl, {1})).size(), 1u);  // answered at the old level
    EXPECT_TRUE(bus.exchange(dynamixel::write(pr, 1, led, {1}), 1, kSilenceWait).empty());  // level 1: no write answered
    EXPECT_EQ(bus.value(1, led, 1), 1);                                     // ... but done, and reads are
    EXPECT_EQ(bus.exchange(ping(pr, 1)).size(), 1u);
    EXPECT_TRUE(bus.exchange(dynamixel::write(pr, 1, srl, {0}), 1, kSilenceWait).empty());  // at level 1: not answered
    EXPECT_TRUE(bus.exchange(dynamixel::read(pr, 1, led, 1), 1, kSilenceWait).empty());  // level 0: only Ping
    EXPECT_EQ(bus.exchange(ping(pr, 1)).size(), 1u);
  }
}

TEST(Emulator, MovingAndPresentVelocityWhileItMoves) {
  {
    EmulatorSettings s = servos("XM430-W350");
    s.initial_positions[1] = 1000;
    ServoEmulator emu(s);
    emu.start();
    RawBus bus(emu);
    EXPECT_EQ(bus.write_value(1, 112, 50, 4), 0);  // Profile Velocity 50 x 0.229 rpm
    EXPECT_EQ(bus.write_value(1, 64, 1, 1), 0);
    EXPECT_EQ(bus.value(1, 122, 1), 0);
    // 2,000 counts at 782 counts/s: 2.6 s, so that a loaded machine still reads it on the way.
    EXPECT_EQ(bus.write_value(1, 116, 3000, 4), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    EXPECT_EQ(bus.value(1, 122, 1), 1);                  // Moving
    EXPECT_NEAR(bus.value(1, 128, 4, true), 50, 1);      // Present Velocity, the profile's
    ASSERT_TRUE(wait_for([&] { return bus.value(1, 132, 4) == 3000; }, 10.0));
    EXPECT_EQ(bus.value(1, 122, 1), 0);
    EXPECT_EQ(bus.value(1, 128, 4, true), 0);
    EXPECT_EQ(bus.write_value(1, 116, 1000, 4), 0);  // back: negative velocity
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    EXPECT_NEAR(bus.value(1, 128, 4, true), -50, 1);
  }
  {
    EmulatorSettings s = servos("MX-28");
    s.initial_positions[1] = 3000;
    ServoEmulator emu(s);
    emu.start();
    RawBus bus(emu);
    EXPECT_EQ(bus.write_value(1, 32, 200, 2), 0);  // Moving Speed 200 x 0.114 rpm
    EXPECT_EQ(bus.write_value(1, 24, 1, 1), 0);
    EXPECT_EQ(bus.write_value(1, 30, 500, 2), 0);  // clockwise, 2,500 counts at 1,556 counts/s
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    EXPECT_EQ(bus.value(1, 46, 1), 1);
    const std::int64_t speed = bus.value(1, 38, 2);
    EXPECT_EQ(speed & 1024, 1024);           // bit 10: clockwise
    EXPECT_NEAR(speed & 1023, 200, 1);
  }
}

TEST(Emulator, BulkReadAnswersEachServoInTheOrderAsked) {
  {
    EmulatorSettings s = servos("XM430-W350", {1, 2});
    s.initial_positions[2] = 1234;
    ServoEmulator emu(s);
    emu.start();
    RawBus bus(emu);
    // ID 2: Present Position (132, 4 bytes); ID 1: Model Number (0, 2 bytes).
    const Bytes q = {2, 132, 0, 4, 0, 1, 0, 0, 2, 0};
    const auto r = bus.exchange(encode(Protocol::k2, kBroadcastId, inst::kBulkRead, q), 2);
    ASSERT_EQ(r.size(), 2u);
    EXPECT_EQ(r[0].id, 2);
    EXPECT_EQ(get_le(r[0].params.data(), 4), 1234u);
    EXPECT_EQ(r[1].id, 1);
    EXPECT_EQ(get_le(r[1].params.data(), 2), 1020u);
  }
  {
    EmulatorSettings s = servos("MX-28", {1, 2});
    s.initial_positions[1] = 777;
    ServoEmulator emu(s);
    emu.start();
    RawBus bus(emu);
    // Protocol 1.0: 0x00, then length, ID, address.
    const Bytes q = {0x00, 2, 1, 36, 1, 2, 3};
    const auto r = bus.exchange(encode(Protocol::k1, kBroadcastId, inst::kBulkRead, q), 2);
    ASSERT_EQ(r.size(), 2u);
    EXPECT_EQ(r[0].id, 1);
    EXPECT_EQ(get_le(r[0].params.data(), 2), 777u);
    EXPECT_EQ(r[1].id, 2);
    EXPECT_EQ(r[1].params, Bytes({2}));  // its ID
  }
  {
    ServoEmulator emu(servos("RX-28", {1}));
    emu.start();
    RawBus bus(emu);
    // The RX-28 has no Bulk Read: it stays silent.
    EXPECT_TRUE(bus.exchange(encode(Protocol::k1, kBroadcastId, inst::kBulkRead, {0x00, 2, 1, 36}), 1, kSilenceWait).empty());
  }
}

TEST(Emulator, BulkWriteWritesEachServoAndNoneAnswers) {
  ServoEmulator emu(servos("XM430-W350", {1, 2}));
  emu.start();
  RawBus bus(emu);
  // ID 1: LED (65) = 1; ID 2: Profile Velocity (112) = 300.
  const Bytes q = {1, 65, 0, 1, 0, 1, 2, 112, 0, 4, 0, 0x2C, 0x01, 0, 0};
  EXPECT_TRUE(bus.exchange(encode(Protocol::k2, kBroadcastId, inst::kBulkWrite, q), 1, kSilenceWait).empty());
  EXPECT_EQ(bus.value(1, 65, 1), 1);
  EXPECT_EQ(bus.value(2, 112, 4), 300);
}

TEST(Emulator, FastSyncReadIsOneStatusPacketWithARunningCrc) {
  EmulatorSettings s = servos("XM430-W350", {3, 7, 4});
  s.initial_positions = {{3, 100}, {7, 200}, {4, 300}};
  ServoEmulator emu(s);
  emu.start();
  RawBus bus(emu);
  Bytes raw;
  const auto r = bus.exchange(encode(Protocol::k2, kBroadcastId, inst::kFastSyncRead, {132, 0, 4, 0, 3, 7, 4}), 1,
                              kReplyWait, &raw);
  ASSERT_EQ(r.size(), 1u);      // one packet, whose last CRC holds for all of it
  ASSERT_EQ(raw.size(), 8u + 3 * (4 + 4));
  EXPECT_EQ(raw[4], 0xFE);      // from the broadcast ID
  EXPECT_EQ(get_le(raw.data() + 5, 2), 25u);  // 1 + 3 x (4 + 4): the e-manual's 0x19 for this shape
  EXPECT_EQ(raw[7], 0x55);
  const std::int64_t want[3][2] = {{3, 100}, {7, 200}, {4, 300}};
  for (int k = 0; k < 3; ++k) {
    const std::uint8_t* b = raw.data() + 8 + 8 * k;
    EXPECT_EQ(b[0], 0);        // error
    EXPECT_EQ(b[1], want[k][0]);
    EXPECT_EQ(get_le(b + 2, 4), static_cast<std::uint32_t>(want[k][1]));
    EXPECT_EQ(get_le(b + 6, 2), crc16(raw.data(), 8 + 8 * k + 6));  // the CRC of everything before it
  }
}

TEST(Emulator, RegWriteWaitsForAction) {
  for (const char* model : {"XM430-W350", "MX-28"}) {
    SCOPED_TRACE(model);
    ServoEmulator emu(servos(model));
    emu.start();
    RawBus bus(emu);
    const Protocol pr = bus.protocol();
    const std::uint16_t led = pr == Protocol::k2 ? 65 : 25, registered = pr == Protocol::k2 ? 69 : 44;
    Bytes q;
    put_le(&q, led, pr == Protocol::k2 ? 2 : 1);
    q.push_back(1);
    EXPECT_EQ(bus.error(bus.one(encode(pr, 1, inst::kRegWrite, q))), 0);
    EXPECT_EQ(bus.value(1, registered, 1), 1);
    EXPECT_EQ(bus.value(1, led, 1), 0);
    EXPECT_EQ(bus.error(bus.one(encode(pr, 1, inst::kAction, {}))), 0);
    EXPECT_EQ(bus.value(1, led, 1), 1);
    EXPECT_EQ(bus.value(1, registered, 1), 0);
    EXPECT_EQ(bus.error(bus.one(encode(pr, 1, inst::kAction, {}))), pr == Protocol::k2 ? 2 : 0x40);  // nothing registered
  }
}

TEST(Emulator, ClearBringsThePositionWithinOneTurnWhenStill) {
  EmulatorSettings s = servos("XM430-W350");
  s.initial_positions[1] = 10000;
  ServoEmulator emu(s);
  emu.start();
  RawBus bus(emu);
  const Bytes clear = {0x01, 0x44, 0x58, 0x4C, 0x22};
  // The e-manual's packet for ID 1.
  EXPECT_EQ(encode(Protocol::k2, 1, inst::kClear, clear),
            Bytes({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x10, 0x01, 0x44, 0x58, 0x4C, 0x22, 0xB1, 0xDC}));
  EXPECT_EQ(bus.write_value(1, 11, 4, 1), 0);
  EXPECT_EQ(bus.write_value(1, 112, 100, 4), 0);  // 4,000 counts at 1,563 counts/s: 2.6 s
  EXPECT_EQ(bus.write_value(1, 64, 1, 1), 0);
  EXPECT_EQ(bus.write_value(1, 116, 14000, 4), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(bus.one(encode(Protocol::k2, 1, inst::kClear, clear)).error, 1);  // moving: Result Fail
  ASSERT_TRUE(wait_for([&] { return bus.value(1, 132, 4) == 14000; }, 10.0));
  EXPECT_EQ(bus.one(encode(Protocol::k2, 1, inst::kClear, clear)).error, 0);
  EXPECT_EQ(bus.value(1, 132, 4), 14000 % 4096);
  EXPECT_EQ(bus.value(1, 116, 4), 14000 % 4096);  // the goal comes along: it does not turn back
}

TEST(Emulator, IndirectAddressesMapRamBytes) {
  EmulatorSettings s = servos("XM430-W350");
  s.initial_positions[1] = 0x0102;
  ServoEmulator emu(s);
  emu.start();
  RawBus bus(emu);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(bus.write_value(1, 168 + 2 * k, 132 + k, 2), 0);  // Present Position
  EXPECT_EQ(bus.write_value(1, 176, 65, 2), 0);                                            // LED
  EXPECT_EQ(bus.value(1, 224, 4), 0x0102);        // Indirect Data 1 to 4 read as the position
  EXPECT_EQ(bus.write_value(1, 228, 1, 1), 0);    // Indirect Data 5 writes the LED
  EXPECT_EQ(bus.value(1, 65, 1), 1);
  EXPECT_EQ(bus.write_value(1, 224, 5, 1), 7);    // through to Present Position: read-only
  EXPECT_EQ(bus.write_value(1, 178, 7, 2), 4);    // an indirect address into the EEPROM: out of range
}

// Whatever a lab's tool sends (any instruction, any ID, parameters of any length and content,
// framed correctly), the emulator keeps serving: no crash, no hang, and a broadcast ping is still
// answered. A client that stops reading loses replies instead of stalling the emulator.
TEST(Emulator, ArbitraryInstructionsNeverStopIt) {
  for (const char* model : {"XM430-W350", "MX-28", "RX-28"}) {
    SCOPED_TRACE(model);
    ServoEmulator emu(servos(model, {1, 2, 3}));
    emu.start();
    RawBus bus(emu);
    const Protocol pr = bus.protocol();
    filter::Rng rng(11);
    const std::uint8_t instructions[] = {inst::kPing,     inst::kRead,     inst::kWrite,        inst::kRegWrite,
                                         inst::kAction,   0x06,            inst::kReboot,       inst::kClear,
                                         inst::kSyncRead, inst::kSyncWrite, inst::kFastSyncRead, inst::kBulkRead,
                                         inst::kBulkWrite, 0x7F};
    for (int k = 0; k < 1500; ++k) {
      const std::uint8_t instruction = instructions[static_cast<int>(rng.uniform() * 14) % 14];
      const double r = rng.uniform();
      const std::uint8_t id = r < 0.3 ? kBroadcastId : static_cast<std::uint8_t>(1 + static_cast<int>(rng.uniform() * 4));
      Bytes params(static_cast<std::size_t>(rng.uniform() * 24));
      for (std::uint8_t& b : params) b = static_cast<std::uint8_t>(rng.uniform() * 256);
      if (!params.empty() && rng.uniform() < 0.5) params[0] = static_cast<std::uint8_t>(rng.uniform() * 80);  // a real address
      bus.exchange(encode(pr, id, instruction, params), 64, 0.0);  // sent, whatever comes back read and let go
    }
    // Broadcast pings with nobody reading the replies (90 to 210 kB of them).
    {
      const int fd = ::open(emu.path().c_str(), O_RDWR | O_NOCTTY);
      ASSERT_GE(fd, 0);
      const Bytes p = ping(pr, kBroadcastId);
      const std::uint64_t before = emu.counters().requests;
      for (int k = 0; k < 5000; ++k) ASSERT_EQ(::write(fd, p.data(), p.size()), static_cast<ssize_t>(p.size()));
      ASSERT_TRUE(wait_for([&] { return emu.counters().requests >= before + 5000; }, 60.0));
      EXPECT_GT(emu.counters().unread_bytes_lost, 0u);
      ::close(fd);
    }
    EXPECT_FALSE(bus.exchange(ping(pr, kBroadcastId), 1, kReplyWait).empty());
  }
}

TEST(Emulator, WireTimingGivesRepliesTheirTimeOnTheBus) {
  EmulatorSettings s = servos("XM430-W350");
  s.wire_timing = true;
  s.usb_latency_s = 0.016;  // an FTDI adapter's default latency timer
  ServoEmulator emu(s);
  emu.start();
  RawBus bus(emu);
  bus.exchange(ping(Protocol::k2, 1));
  // Ping (10 bytes) and its status (14 bytes) at 57,600 baud, 10 bits a byte: 4.17 ms; the
  // Return Delay Time, 250 x 2 us; the latency timer. The reply can come later, never sooner.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(bus.exchange(ping(Protocol::k2, 1)).size(), 1u);
  const double s1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s1, 24 * 10 / 57600.0 + 500e-6 + 0.016);
}

TEST(Emulator, PlantServosReportWhatThePlantSets) {
  EmulatorSettings s = servos("XM430-W350", {1, 2});
  s.plant_ids = {1};
  ServoEmulator emu(s);
  emu.start();
  RawBus bus(emu);
  // Before torque: where the plant put the shaft, its velocity and the load on the horn.
  // -782 counts/s is -11.46 rpm, -50 units of 0.229 rpm; 0.5 N m at the XM430's 4.1 N m per
  // 2.3 A is 0.280 A, 104 units of 2.69 mA.
  emu.set_plant_state(1, 1500.4, -782.0, 0.5);
  EXPECT_EQ(bus.value(1, 132, 4), 1500);
  EXPECT_EQ(bus.value(1, 128, 4, true), -50);
  EXPECT_EQ(bus.value(1, 126, 2, true), 104);
  emu.set_plant_state(1, 1500.0, 0.0, -0.5);
  EXPECT_EQ(bus.value(1, 126, 2, true), -104);
  // Torque on takes the present position as goal; a goal moves nothing by itself (the plant
  // does), and Moving holds until the plant reports the goal.
  EXPECT_EQ(bus.write_value(1, 64, 1, 1), 0);
  EXPECT_EQ(bus.value(1, 116, 4), 1500);
  EXPECT_EQ(bus.value(1, 122, 1), 0);
  EXPECT_EQ(bus.write_value(1, 116, 2000, 4), 0);
  EXPECT_EQ(emu.servo(1).goal, 2000);
  EXPECT_EQ(bus.value(1, 132, 4), 1500);
  EXPECT_EQ(bus.value(1, 122, 1), 1);
  emu.set_plant_state(1, 2000.2, 0.0, 0.0);
  EXPECT_EQ(bus.value(1, 132, 4), 2000);
  EXPECT_EQ(bus.value(1, 122, 1), 0);
  // Servo 2 is an ordinary emulated servo; the plant cannot set it, nor a servo not on the bus.
  EXPECT_THROW(emu.set_plant_state(2, 1.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(emu.set_plant_state(1, NAN, 0.0, 0.0), std::invalid_argument);
  EmulatorSettings off = servos("XM430-W350", {1});
  off.plant_ids = {9};
  EXPECT_THROW(ServoEmulator{off}, std::invalid_argument);
}

TEST(Emulator, EveryPacketThatSetsGoalPositionIsCounted) {
  // The twin server's lockstep advances the twin once per goal packet: a packet that writes Goal
  // Position counts even when it repeats the goal (a hold); torque coming on (which takes the
  // present position as goal inside the servo) and other registers do not.
  EmulatorSettings s = servos("XM430-W350", {1});
  s.plant_ids = {1};
  ServoEmulator emu(s);
  emu.start();
  RawBus bus(emu);
  emu.set_plant_state(1, 1500.0, 0.0, 0.0);
  EXPECT_EQ(bus.write_value(1, 64, 1, 1), 0);
  EXPECT_EQ(emu.servo(1).goal_writes, 0u);
  EXPECT_EQ(bus.write_value(1, 116, 1600, 4), 0);
  EXPECT_EQ(bus.write_value(1, 116, 1600, 4), 0);
  EXPECT_EQ(emu.servo(1).goal_writes, 2u);
  EXPECT_EQ(bus.write_value(1, 112, 20, 4), 0);  // Profile Velocity
  EXPECT_EQ(emu.servo(1).goal_writes, 2u);
  EXPECT_EQ(emu.servo(1).goal, 1600);
}

TEST(Faults, TheReplyWindowCoversTheBytesAtTheBaud) {
  // A SyncRead of the feedback block (126 to 135, 10 bytes) from four XM430s at 57,600 baud:
  // its request (18 bytes) and the four status packets (21 bytes each) are 102 bytes, 17.7 ms
  // on the wire, with the Return Delay Time (0.5 ms) and the adapter's 1 ms latency timer: the
  // last reply comes after 19.2 ms, never sooner. A 10 ms timeout counted from the request
  // misses it every time; counted beyond the bytes' time (ROBOTIS's SDK's rule, 27.7 ms in all)
  // it is met.
  EmulatorSettings es = bus_for(kXm);
  es.wire_timing = true;
  es.usb_latency_s = 0.001;
  ServoEmulator emu(es);
  emu.start();
  const std::vector<std::uint8_t> ids = {2, 3, 4, 1};
  for (int baud : {0, 57600}) {
    SerialPort port(emu.path(), 57600);
    Bus b(&port, Protocol::k2, BusSettings{0.01, 0, baud});
    int ok = 0;
    for (int i = 0; i < 10; ++i) {
      std::vector<Bytes> data;
      ok += b.sync_read(ids, 126, 10, &data).ok();
    }
    if (baud == 0) EXPECT_EQ(ok, 0) << "replies came sooner than their bytes take at 57,600 baud";
    else EXPECT_GE(ok, 9) << "the window beyond the bytes' time was missed (a loaded machine may miss one)";
  }
}

}  // namespace
}  // namespace ijpf::dynamixel
