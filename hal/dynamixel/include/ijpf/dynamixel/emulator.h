// An emulated bus of Dynamixel servos on a pseudo-terminal: the backend opens the pty's slave
// path as it would /dev/ttyUSB0 and speaks the real protocol to it. Each servo keeps the whole
// control table of its model (XM430-W350 on Protocol 2.0, MX-28 or RX-28 on Protocol 1.0) with
// the e-manual's factory defaults, and answers as the e-manual describes:
// - writes: read-only items and gaps refused (Access Error; Protocol 1.0 Range Error), values
//   out of an item's range refused (Data Range Error; Protocol 1.0 Range Error), goals beyond
//   their limit items refused (Data Limit Error; Protocol 1.0 Angle Limit Error), the position
//   limits only in position mode (3) and MX joint mode, an item written in part refused (Data
//   Length Error), EEPROM while torque is on refused (Protocol 2.0), Lock (Protocol 1.0) holding
//   the EEPROM (MX-28) or everything but 24 to 35 (RX-28) until power-off; nothing of a refused
//   write is applied;
// - the XM430's indirect addresses (168 to 251, 578 to 661) map their data bytes onto RAM;
// - a new ID takes effect at once (the reply to that write still comes from the old ID);
//   Status Return Level 0 answers only Ping, 1 Ping and reads, 2 everything (the write that sets
//   it is answered at the old level);
// - instructions: Ping, Read, Write, Reg Write and Action, Reboot, Sync Read and Write, Bulk Read
//   (Protocol 2.0, and the MX-28's Protocol 1.0 form) and Bulk Write, Fast Sync Read (one
//   combined status packet), Clear (the multi-turn count, only while the servo stands still);
// - the present position moves toward the goal at the profile velocity in real time, with
//   Moving and Present Velocity (Speed) set while it does; torque on takes the present position
//   as goal;
// - with wire_timing, every reply comes when a real bus would give it: the request's bytes at
//   the baud (10 bits a byte), the servo's Return Delay Time, the reply's bytes, and a USB
//   adapter's latency timer on top.
//
// Faults, seeded: with probability fault_rate a request's answer is faulted (one of its replies
// gets a flipped bit, is dropped, or comes late); servos can be made silent (never answer) or
// given hardware error bits (the servo turns its torque off and sets the alert bit, as an XM430
// does). A line set to another baud than the bus's hears nothing (a real UART would see framing
// errors and garbage).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "ijpf/dynamixel/control_table.h"
#include "ijpf/dynamixel/protocol.h"

namespace ijpf::dynamixel {

struct EmulatorSettings {
  std::string model = "XM430-W350";  // or "MX-28" (Protocol 1.0)
  std::vector<int> ids = {1, 2, 3, 4};
  int baud = 57600;
  std::string link;                // a symlink to the pty's slave, if given
  std::uint64_t seed = 1;
  double fault_rate = 0.0;         // per request that asks for replies
  bool fault_corrupt = true, fault_drop = true, fault_late = true;
  double late_s = 0.05;            // how late a late reply is
  std::vector<int> silent_ids;     // servos that take instructions but never answer
  std::map<int, int> initial_positions;  // counts; default mid-range
  // A spring on each horn: the output torque a servo reports (Present Current or Present Load)
  // is this times the angle (rad) it has turned from its initial position. 0: a bare servo.
  double load_nm_per_rad = 0.0;
  // Replies at the time a real bus and adapter would give them (see above); the latency timer
  // of the USB adapter (FTDI's default is 16 ms, ROBOTIS recommends setting 1 ms).
  bool wire_timing = false;
  double usb_latency_s = 0.001;
  // Servos whose shafts a plant outside the emulator moves (the twin server's fingers): the
  // emulator keeps their control tables, goals and torque as for any servo, but their present
  // position, velocity and load are what the plant last gave set_plant_state(); without torque
  // they stay where the plant left them.
  std::vector<int> plant_ids;
};

struct EmulatedServo {
  int id = 0;
  bool torque = false;
  double position = 0;         // counts, continuous
  double initial = 0;          // counts, where it started (the load spring's rest)
  std::int64_t goal = 0;       // counts
  std::uint8_t hardware_error = 0;
  std::int64_t last_reported = -1;  // the present position in the last intact reply sent
  std::uint64_t torque_on_count = 0, torque_off_count = 0;
  double velocity = 0;         // counts per second, signed, while it moves
  bool plant = false;          // moved by a plant outside (EmulatorSettings::plant_ids)
  double plant_load_nm = 0;    // the plant's output torque on the horn, counter-clockwise positive
  std::uint64_t goal_writes = 0;  // writes (Write, Sync, Bulk, Action) that set Goal Position
};

struct EmulatorCounters {
  std::uint64_t requests = 0;          // instruction packets taken
  std::uint64_t replies = 0;           // status packets sent intact
  std::uint64_t faulted_requests = 0;  // requests whose answer was faulted
  std::uint64_t corrupted = 0, dropped = 0, late = 0;
  std::uint64_t silent = 0;            // replies a silent servo did not send
  std::uint64_t mismatched_baud_bytes = 0;  // heard while the line was at another baud
  std::uint64_t bad_frames = 0;        // corrupt frames from the host
  std::uint64_t unread_bytes_lost = 0; // reply bytes lost because the host did not read them
};

class ServoEmulator {
 public:
  // Opens the pty (and the link). Throws std::runtime_error naming what failed.
  explicit ServoEmulator(EmulatorSettings settings);
  ~ServoEmulator();
  ServoEmulator(const ServoEmulator&) = delete;
  ServoEmulator& operator=(const ServoEmulator&) = delete;

  // The slave side, for the backend to open (the link if there is one).
  std::string path() const;
  const ServoModel& model() const { return *model_; }

  // Serve requests until `stop` is set (the command's main loop), or in a thread of its own.
  void serve(const std::atomic<bool>& stop);
  void start();
  void stop();

  // From any thread.
  std::vector<EmulatedServo> servos() const;
  EmulatedServo servo(int id) const;
  EmulatorCounters counters() const;
  // A control-table entry of one servo, as the servo holds it.
  std::uint32_t register_value(int id, std::uint16_t address, int size) const;
  // Sets hardware error bits (hw::kOverload, ...) on a servo now: it turns its torque off.
  void inject_hardware_error(int id, std::uint8_t bits);
  // Changes the probability of a faulted answer (0 to stop faults).
  void set_fault_rate(double rate);
  // A plant servo's state now: position (counts, continuous), velocity (counts/s, signed) and
  // the output torque on its horn (N m, counter-clockwise positive, as Present Current or Load
  // reports it). Throws std::invalid_argument for a servo that is not a plant servo.
  void set_plant_state(int id, double position_counts, double velocity_counts_s, double load_nm);

 private:
  struct Servo;
  struct Reply;
  void poll_once(int timeout_ms);
  void handle(const Packet& p);
  void advance();
  void reply(Servo& s, std::uint8_t error, const Bytes& params, std::int64_t position = -1, int id = -1);
  void send_replies(const std::vector<Reply>& replies);
  void send_fast_reply(const std::vector<Reply>& replies);
  // The replies of servos that answer (silent ones counted and left out).
  std::vector<Reply> audible(const std::vector<Reply>& replies);
  // Whether this answer of `count` replies is faulted: the kind (0 a flipped bit, 1 dropped,
  // 2 late) and which reply in *index; -1 when it goes out intact.
  int pick_fault(std::size_t count, std::size_t* index);
  void flip_a_bit(Bytes* packet);
  void sleep_late();
  void put_on_wire(const Bytes& packet);
  // Waits (the mutex released) until a reply of `bytes` bytes from `s` would have reached the
  // host, with wire_timing; nothing otherwise.
  void wait_for_wire(Servo& s, std::size_t bytes);
  std::uint8_t write_table(Servo& s, std::uint16_t address, const Bytes& data);
  // error: 0, or the protocol's error for a read outside the table.
  Bytes read_table(Servo& s, std::uint16_t address, std::uint16_t length, std::uint8_t* error);
  // Whether `s` answers `instruction` at its Status Return Level (Ping always).
  bool answers(const Servo& s, std::uint8_t instruction) const;
  Servo* find(int id);
  double uniform();

  EmulatorSettings settings_;
  const ServoModel* model_;
  int master_ = -1, slave_ = -1;
  std::string slave_path_;
  std::unique_ptr<Parser> parser_;
  std::vector<std::unique_ptr<Servo>> servos_;
  mutable std::mutex mutex_;
  EmulatorCounters counters_;
  std::uint64_t rng_state_;
  std::chrono::steady_clock::time_point last_advance_;
  // wire_timing: when the request being answered had reached the servos, and when the bus is
  // free again (the last reply's last byte).
  std::chrono::steady_clock::time_point request_end_, bus_free_;
  bool host_not_reading_ = false;  // the last reply did not fit in the pty's buffer
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// "1,2,3,4" -> {1, 2, 3, 4}; throws std::invalid_argument naming the bad item.
std::vector<int> parse_ids(const std::string& list);

}  // namespace ijpf::dynamixel
