#include "ijpf/dynamixel/emulator.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "ijpf/dynamixel/serial_port.h"

namespace ijpf::dynamixel {

struct ServoEmulator::Servo {
  EmulatedServo state;
  Bytes table;
  // A Reg Write waiting for Action: its address and data.
  bool registered = false;
  std::uint16_t registered_address = 0;
  Bytes registered_data;
};

struct ServoEmulator::Reply {
  Servo* servo;
  std::uint8_t error;
  Bytes params;
  std::int64_t position;  // the present position the reply tells, -1 if none
  int id = -1;            // the ID it comes from, if not the servo's own (after an ID write)
};

namespace {


// Register 8 of the XM430 (and 4 of the MX-28, in its own coding) for the baud.
std::uint8_t baud_register(const ServoModel& m, int baud) {
  if (m.protocol == Protocol::k2) {
    switch (baud) {
      case 9600: return 0;
      case 57600: return 1;
      case 115200: return 2;
      case 1000000: return 3;
      case 2000000: return 4;
      case 3000000: return 5;
      case 4000000: return 6;
      case 4500000: return 7;
    }
    return 1;
  }
  return static_cast<std::uint8_t>(std::lround(2000000.0 / baud - 1));  // MX-28: 2 Mbps / (n + 1)
}

void put(Bytes* t, Entry e, std::uint32_t v) {
  if (!e.ok()) return;
  for (int i = 0; i < e.size; ++i) (*t)[e.address + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
std::int64_t get(const Bytes& t, Entry e) {
  if (!e.ok()) return 0;
  const std::uint32_t u = get_le(t.data() + e.address, e.size);
  if (e.size == 4) return static_cast<std::int32_t>(u);
  return u;
}

}  // namespace

std::vector<int> parse_ids(const std::string& list) {
  std::vector<int> ids;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end || v < 0 || v > 252)
      throw std::invalid_argument("servo ID '" + item + "': expected an integer 0 to 252");
    if (std::find(ids.begin(), ids.end(), static_cast<int>(v)) != ids.end())
      throw std::invalid_argument("servo ID " + item + " given twice");
    ids.push_back(static_cast<int>(v));
  }
  if (ids.empty()) throw std::invalid_argument("no servo IDs in '" + list + "'");
  return ids;
}

ServoEmulator::ServoEmulator(EmulatorSettings settings) : settings_(std::move(settings)) {
  model_ = find_model(settings_.model);
  if (!model_) throw std::invalid_argument("servo model '" + settings_.model + "': expected XM430-W350, MX-28 or RX-28");
  if (!termios_speed(settings_.baud)) throw std::invalid_argument("baud " + std::to_string(settings_.baud) + ": not a supported rate");
  if (!(settings_.fault_rate >= 0 && settings_.fault_rate <= 1))
    throw std::invalid_argument("fault rate " + std::to_string(settings_.fault_rate) + ": expected 0 to 1");
  parser_ = std::make_unique<Parser>(model_->protocol);
  rng_state_ = settings_.seed * 0x9E3779B97F4A7C15ULL + 0x6a09e667f3bcc909ULL;

  for (int id : settings_.plant_ids)
    if (std::find(settings_.ids.begin(), settings_.ids.end(), id) == settings_.ids.end())
      throw std::invalid_argument("servo emulator: plant servo " + std::to_string(id) + " is not on the bus");
  for (int id : settings_.ids) {
    auto s = std::make_unique<Servo>();
    s->state.id = id;
    s->table.assign(model_->table_size, 0);
    Bytes& t = s->table;
    // The e-manual's factory defaults, then what this bus sets: the ID, the baud.
    for (const Register& r : model_->registers)
      put(&t, {r.address, r.size}, static_cast<std::uint32_t>(r.initial));
    put(&t, model_->id_entry, static_cast<std::uint32_t>(id));
    put(&t, model_->protocol == Protocol::k2 ? Entry{8, 1} : Entry{4, 1}, baud_register(*model_, settings_.baud));
    const auto init = settings_.initial_positions.find(id);
    s->state.position = init != settings_.initial_positions.end() ? init->second : (model_->max_count + 1) / 2;
    s->state.initial = s->state.position;
    s->state.plant = std::find(settings_.plant_ids.begin(), settings_.plant_ids.end(), id) != settings_.plant_ids.end();
    s->state.goal = std::lround(s->state.position);
    put(&t, model_->present_position, static_cast<std::uint32_t>(s->state.goal));
    put(&t, model_->goal_position, static_cast<std::uint32_t>(s->state.goal));
    servos_.push_back(std::move(s));
  }

  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
    throw std::runtime_error(std::string("servo emulator: cannot open a pseudo-terminal: ") + std::strerror(errno));
  char name[128];
  if (::ptsname_r(master_, name, sizeof name) != 0)
    throw std::runtime_error(std::string("servo emulator: ptsname: ") + std::strerror(errno));
  slave_path_ = name;
  // Hold the slave open ourselves: the master then never sees a hang-up between clients, and the
  // line keeps its settings (raw, the bus's baud) until a client sets its own.
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_ < 0) throw std::runtime_error("servo emulator: cannot open " + slave_path_ + ": " + std::strerror(errno));
  termios t{};
  ::tcgetattr(slave_, &t);
  ::cfmakeraw(&t);
  ::cfsetispeed(&t, termios_speed(settings_.baud));
  ::cfsetospeed(&t, termios_speed(settings_.baud));
  ::tcsetattr(slave_, TCSANOW, &t);
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);

  if (!settings_.link.empty()) {
    struct stat st{};
    if (::lstat(settings_.link.c_str(), &st) == 0) {
      if (!S_ISLNK(st.st_mode))
        throw std::runtime_error("servo emulator: --link " + settings_.link + ": exists and is not a symlink");
      ::unlink(settings_.link.c_str());
    }
    if (::symlink(slave_path_.c_str(), settings_.link.c_str()) != 0)
      throw std::runtime_error("servo emulator: --link " + settings_.link + ": " + std::strerror(errno));
  }
  last_advance_ = std::chrono::steady_clock::now();
}

ServoEmulator::~ServoEmulator() {
  stop();
  if (!settings_.link.empty()) {
    char target[256] = {0};
    if (::readlink(settings_.link.c_str(), target, sizeof target - 1) > 0 && slave_path_ == target)
      ::unlink(settings_.link.c_str());
  }
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

std::string ServoEmulator::path() const { return settings_.link.empty() ? slave_path_ : settings_.link; }

double ServoEmulator::uniform() {
  // splitmix64: the emulator's own stream, seeded from its settings.
  std::uint64_t z = (rng_state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return (z >> 11) * 0x1.0p-53;
}

ServoEmulator::Servo* ServoEmulator::find(int id) {
  for (auto& s : servos_)
    if (s->state.id == id) return s.get();
  return nullptr;
}

void ServoEmulator::start() {
  stop_ = false;
  thread_ = std::thread([this] { serve(stop_); });
}

void ServoEmulator::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void ServoEmulator::serve(const std::atomic<bool>& stop) {
  while (!stop) poll_once(5);
}

std::vector<EmulatedServo> ServoEmulator::servos() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EmulatedServo> v;
  for (const auto& s : servos_) v.push_back(s->state);
  return v;
}

EmulatedServo ServoEmulator::servo(int id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& s : servos_)
    if (s->state.id == id) return s->state;
  throw std::invalid_argument("servo emulator: no servo " + std::to_string(id));
}

EmulatorCounters ServoEmulator::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

std::uint32_t ServoEmulator::register_value(int id, std::uint16_t address, int size) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& s : servos_)
    if (s->state.id == id) {
      if (address + size > static_cast<int>(s->table.size())) throw std::invalid_argument("servo emulator: address out of the table");
      return get_le(s->table.data() + address, size);
    }
  throw std::invalid_argument("servo emulator: no servo " + std::to_string(id));
}

void ServoEmulator::set_fault_rate(double rate) {
  std::lock_guard<std::mutex> lock(mutex_);
  settings_.fault_rate = rate;
}

void ServoEmulator::set_plant_state(int id, double position_counts, double velocity_counts_s, double load_nm) {
  std::lock_guard<std::mutex> lock(mutex_);
  Servo* s = find(id);
  if (!s || !s->state.plant) throw std::invalid_argument("servo emulator: servo " + std::to_string(id) + " is not moved by a plant");
  if (!std::isfinite(position_counts) || !std::isfinite(velocity_counts_s) || !std::isfinite(load_nm))
    throw std::invalid_argument("servo emulator: servo " + std::to_string(id) + ": the plant's state is not finite");
  s->state.position = position_counts;
  s->state.velocity = velocity_counts_s;
  s->state.plant_load_nm = load_nm;
}

void ServoEmulator::inject_hardware_error(int id, std::uint8_t bits) {
  std::lock_guard<std::mutex> lock(mutex_);
  Servo* s = find(id);
  if (!s) throw std::invalid_argument("servo emulator: no servo " + std::to_string(id));
  s->state.hardware_error |= bits;
  if (model_->protocol == Protocol::k2) s->table[model_->hardware_error_status.address] = s->state.hardware_error;
  if (s->state.torque) ++s->state.torque_off_count;
  s->state.torque = false;
  put(&s->table, model_->torque_enable, 0);
}

void ServoEmulator::advance() {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_advance_).count();
  last_advance_ = now;
  const double counts_per_rad = model_->counts_per_rev / (2 * M_PI);
  const bool v2 = model_->protocol == Protocol::k2;
  for (auto& sp : servos_) {
    Servo& s = *sp;
    bool moving = false;
    if (s.state.plant) {
      // The plant moved the shaft; the profile runs while the reported position is not the goal.
      moving = s.state.torque && std::lround(s.state.position) != s.state.goal;
    } else if (s.state.velocity = 0; s.state.torque) {
      const std::int64_t v = get(s.table, v2 ? model_->profile_velocity : model_->moving_speed);
      const double speed = v > 0 ? std::min(v * model_->velocity_unit_rpm * 2 * M_PI / 60, model_->max_speed_rad_s)
                                 : model_->max_speed_rad_s;
      const double step = speed * counts_per_rad * dt;
      const double d = s.state.goal - s.state.position;
      s.state.position = std::abs(d) <= step ? static_cast<double>(s.state.goal) : s.state.position + std::copysign(step, d);
      // Still on the way while the position it reports is not the goal (a count short of it
      // counts as on the way; within the last count it has arrived).
      moving = std::lround(s.state.position) != s.state.goal;
      if (moving) s.state.velocity = std::copysign(speed * counts_per_rad, d);
    }
    put(&s.table, model_->present_position, static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(s.state.position))));
    // Present Velocity (0.229 rpm, signed) or Present Speed (the moving-speed unit, bit 10 set
    // for clockwise, decreasing counts); Moving while the goal is not reached (a position profile
    // running: XM430 Moving is also 1 then, whatever the velocity).
    const double rpm = s.state.velocity / model_->counts_per_rev * 60;
    const long units = std::lround(std::abs(rpm) / model_->velocity_unit_rpm);
    if (v2) {
      put(&s.table, model_->present_velocity,
          static_cast<std::uint32_t>(static_cast<std::int32_t>(rpm < 0 ? -units : units)));
      const std::int64_t threshold = get(s.table, model_->moving_threshold);
      put(&s.table, model_->moving, moving || units > threshold ? 1 : 0);
    } else {
      put(&s.table, model_->present_velocity, static_cast<std::uint32_t>(std::min(1023L, units) | (rpm < 0 ? 1024 : 0)));
      put(&s.table, model_->moving, moving ? 1 : 0);
    }
    // The horn spring's torque, counter-clockwise (increasing counts) positive, in the units of
    // the model's load register (ServoModel: current or 0.1% of stall torque, bit 10 clockwise).
    const double torque = s.state.plant ? s.state.plant_load_nm
                                        : settings_.load_nm_per_rad * (s.state.position - s.state.initial) / counts_per_rad;
    if (model_->present_current.ok()) {
      const long c = std::lround(torque / (model_->torque_per_amp * model_->current_unit_a));
      put(&s.table, model_->present_current, static_cast<std::uint16_t>(static_cast<std::int16_t>(std::clamp(c, -32768L, 32767L))));
    } else if (model_->present_load.ok()) {
      const long m = std::min(1023L, std::lround(std::abs(torque) / (1e-3 * model_->stall_torque_nm)));
      put(&s.table, model_->present_load, static_cast<std::uint32_t>(m | (torque < 0 ? 1024 : 0)));
    }
  }
}

void ServoEmulator::poll_once(int timeout_ms) {
  pollfd p{master_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  std::lock_guard<std::mutex> lock(mutex_);
  advance();
  if (r <= 0 || !(p.revents & POLLIN)) return;
  std::uint8_t buf[1024];
  const ssize_t n = ::read(master_, buf, sizeof buf);
  if (n <= 0) return;
  // The line's baud is what the client set on the slave: at another rate a real servo would
  // hear only framing errors.
  termios t{};
  if (::tcgetattr(slave_, &t) == 0 && ::cfgetospeed(&t) != termios_speed(settings_.baud)) {
    counters_.mismatched_baud_bytes += static_cast<std::uint64_t>(n);
    return;
  }
  if (settings_.wire_timing) {
    // The request's bytes on the wire at the baud, 10 bits each, before a servo has it whole.
    const auto now = std::chrono::steady_clock::now();
    request_end_ = std::max(now, bus_free_) + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                  std::chrono::duration<double>(10.0 * n / settings_.baud));
    bus_free_ = request_end_;
  }
  parser_->feed(buf, static_cast<std::size_t>(n));
  const std::uint64_t bad0 = parser_->counters().crc_errors + parser_->counters().malformed;
  while (auto pkt = parser_->next()) {
    if (model_->protocol == Protocol::k2 && pkt->instruction == inst::kStatus) continue;
    ++counters_.requests;
    handle(*pkt);
  }
  counters_.bad_frames += parser_->counters().crc_errors + parser_->counters().malformed - bad0;
}

namespace {

// XM430 indirect data: the byte at `address` stands for the RAM byte its Indirect Address names.
std::uint16_t resolve(const ServoModel& m, const Bytes& table, std::uint16_t address) {
  if (m.protocol != Protocol::k2) return address;
  int n = -1;
  if (address >= 224 && address < 252) n = address - 224, address = static_cast<std::uint16_t>(168 + 2 * n);
  else if (address >= 634 && address < 662) n = address - 634, address = static_cast<std::uint16_t>(578 + 2 * n);
  if (n < 0) return address;
  return static_cast<std::uint16_t>(get_le(table.data() + address, 2));
}
bool is_indirect_data(const ServoModel& m, std::uint16_t a) {
  return m.protocol == Protocol::k2 && ((a >= 224 && a < 252) || (a >= 634 && a < 662));
}
std::int64_t value_of(const Bytes& t, const Register& r) {
  const std::uint32_t u = get_le(t.data() + r.address, r.size);
  if (!r.is_signed) return u;
  if (r.size == 1) return static_cast<std::int8_t>(u);
  if (r.size == 2) return static_cast<std::int16_t>(u);
  return static_cast<std::int32_t>(u);
}

}  // namespace

Bytes ServoEmulator::read_table(Servo& s, std::uint16_t address, std::uint16_t length, std::uint8_t* error) {
  const bool v2 = model_->protocol == Protocol::k2;
  *error = 0;
  if (address + length > s.table.size()) {
    *error = v2 ? 7 : 0x08;  // outside the table: Access Error (no data), Range Error
    return {};
  }
  Bytes out(length);
  for (std::uint16_t i = 0; i < length; ++i) {
    const std::uint16_t a = static_cast<std::uint16_t>(address + i);
    out[i] = s.table[is_indirect_data(*model_, a) ? resolve(*model_, s.table, a) : a];
  }
  return out;
}

std::uint8_t ServoEmulator::write_table(Servo& s, std::uint16_t address, const Bytes& data) {
  const bool v2 = model_->protocol == Protocol::k2;
  // Error codes as each protocol reports them (Protocol 1.0 has one bit for most of them).
  const std::uint8_t access = v2 ? 7 : 0x08, range = v2 ? 4 : 0x08, length_error = v2 ? 5 : 0x08,
                     limit = v2 ? 6 : 0x02;
  if (data.empty() || address + data.size() > s.table.size()) return access;
  const bool locked = model_->lock.ok() && get(s.table, model_->lock) != 0;
  Bytes t = s.table;
  std::vector<const Register*> touched;
  std::vector<int> bytes_of;
  for (std::size_t i = 0; i < data.size(); ++i) {
    std::uint16_t a = static_cast<std::uint16_t>(address + i);
    if (is_indirect_data(*model_, a)) {
      a = resolve(*model_, s.table, a);
      if (a < model_->ram_start || a >= s.table.size() || is_indirect_data(*model_, a)) return access;
    }
    const Register* r = model_->register_at(a);
    if (!r || !r->writable) return access;  // a gap or a read-only item
    if (v2 && a < model_->ram_start && s.state.torque) return access;  // EEPROM while torque is on
    if (locked && (a < model_->lock_writable_first || a >= model_->lock_writable_end)) return range;
    t[a] = data[i];
    const auto it = std::find(touched.begin(), touched.end(), r);
    if (it == touched.end()) touched.push_back(r), bytes_of.push_back(1);
    else ++bytes_of[it - touched.begin()];
  }
  // Every item written whole, each value in its range, goals within their limits.
  for (std::size_t k = 0; k < touched.size(); ++k) {
    const Register& r = *touched[k];
    if (bytes_of[k] != r.size) return length_error;
    const std::int64_t v = value_of(t, r);
    const std::uint16_t at = r.address;
    auto limit_of = [&](std::uint16_t item) { return value_of(t, *model_->register_at(item)); };
    // Goals against their limit items first (Data Limit Error), then every item's own range.
    if (v2 && ((at == 100 && std::abs(v) > limit_of(36)) ||                                   // Goal PWM, PWM Limit
               (at == model_->goal_current.address && std::abs(v) > limit_of(model_->current_limit.address)) ||
               (at == 104 && std::abs(v) > limit_of(model_->velocity_limit.address))))         // Goal Velocity
      return limit;
    if (v < r.min || v > r.max) return range;
    if (v2 && at == model_->operating_mode.address && v != 0 && v != 1 && v != 3 && v != 4 && v != 5 && v != 16)
      return range;
    if (model_->lock.ok() && at == model_->lock.address && v == 0 && locked) return range;  // until power-off
    if (v2) {
      const std::int64_t mode = limit_of(model_->operating_mode.address);
      if (at == model_->goal_position.address && mode == 3 &&
          (v < limit_of(model_->min_position_limit.address) || v > limit_of(model_->max_position_limit.address)))
        return limit;
    } else if (at == model_->goal_position.address) {
      const std::int64_t cw = limit_of(model_->cw_angle_limit.address), ccw = limit_of(model_->ccw_angle_limit.address);
      const bool wheel = cw == 0 && ccw == 0, multi_turn = model_->max_count == 4095 && cw == 4095 && ccw == 4095;
      if (!wheel && !multi_turn && (v < cw || v > ccw)) return limit;
      if (!multi_turn && (v < 0 || v > model_->max_count)) return range;
    }
  }
  // Accepted: apply, and what follows from it.
  const std::int64_t old_mode = v2 ? get(s.table, model_->operating_mode) : 0;
  s.table = std::move(t);
  if (v2 && get(s.table, model_->operating_mode) != old_mode) {
    // A new operating mode resets the profile, Goal PWM and Goal Current (e-manual).
    put(&s.table, model_->profile_velocity, 0);
    put(&s.table, {108, 4}, 0);
    put(&s.table, {100, 2}, static_cast<std::uint32_t>(get(s.table, {36, 2})));
    put(&s.table, model_->goal_current, static_cast<std::uint32_t>(get(s.table, model_->current_limit)));
  }
  const Entry goal = model_->goal_position;
  auto touched_entry = [&](Entry e) {
    return std::any_of(touched.begin(), touched.end(), [&](const Register* r) { return r->address == e.address; });
  };
  if (touched_entry(model_->id_entry)) s.state.id = static_cast<int>(get(s.table, model_->id_entry));
  if (touched_entry(model_->torque_enable)) {
    const bool on = get(s.table, model_->torque_enable) != 0;
    if (on && s.state.hardware_error) {
      put(&s.table, model_->torque_enable, 0);  // a servo in shutdown stays off until rebooted
    } else if (on != s.state.torque) {
      s.state.torque = on;
      ++(on ? s.state.torque_on_count : s.state.torque_off_count);
      if (on) {  // the XM430 takes the present position as its goal when torque comes on
        s.state.goal = std::lround(s.state.position);
        put(&s.table, goal, static_cast<std::uint32_t>(static_cast<std::int32_t>(s.state.goal)));
      }
    }
  }
  if (touched_entry(goal)) {
    const Register& r = *model_->register_at(goal.address);
    s.state.goal = value_of(s.table, r);
    ++s.state.goal_writes;
  }
  return 0;
}

bool ServoEmulator::answers(const Servo& s, std::uint8_t instruction) const {
  if (instruction == inst::kPing) return true;
  const std::int64_t level = get(s.table, model_->status_return_level);
  const bool read = instruction == inst::kRead || instruction == inst::kSyncRead || instruction == inst::kBulkRead ||
                    instruction == inst::kFastSyncRead;
  return level >= 2 || (level == 1 && read);
}

void ServoEmulator::wait_for_wire(Servo& s, std::size_t bytes) {
  if (!settings_.wire_timing) return;
  using clock = std::chrono::steady_clock;
  auto span = [](double seconds) { return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(seconds)); };
  // The servo waits its Return Delay Time (2 us a unit) after the request, or after the reply
  // before it on the bus; then its bytes take their time; the adapter passes them on when its
  // latency timer runs out.
  const double delay = 2e-6 * static_cast<double>(get(s.table, model_->return_delay_time));
  const clock::time_point start = std::max(request_end_ + span(delay), bus_free_);
  bus_free_ = start + span(10.0 * static_cast<double>(bytes) / settings_.baud);
  const clock::time_point arrive = bus_free_ + span(settings_.usb_latency_s);
  mutex_.unlock();
  std::this_thread::sleep_until(arrive);
  mutex_.lock();
}

std::vector<ServoEmulator::Reply> ServoEmulator::audible(const std::vector<Reply>& replies) {
  std::vector<Reply> sent;
  for (const Reply& r : replies) {
    if (std::find(settings_.silent_ids.begin(), settings_.silent_ids.end(), r.servo->state.id) != settings_.silent_ids.end()) {
      ++counters_.silent;
      continue;
    }
    sent.push_back(r);
  }
  return sent;
}

int ServoEmulator::pick_fault(std::size_t count, std::size_t* index) {
  if (!(settings_.fault_rate > 0 && uniform() < settings_.fault_rate)) return -1;
  std::vector<int> kinds;
  if (settings_.fault_corrupt) kinds.push_back(0);
  if (settings_.fault_drop) kinds.push_back(1);
  if (settings_.fault_late) kinds.push_back(2);
  if (kinds.empty()) return -1;
  *index = std::min<std::size_t>(static_cast<std::size_t>(uniform() * count), count - 1);
  ++counters_.faulted_requests;
  return kinds[std::min<std::size_t>(static_cast<std::size_t>(uniform() * kinds.size()), kinds.size() - 1)];
}

void ServoEmulator::flip_a_bit(Bytes* packet) {
  const std::size_t byte = std::min<std::size_t>(static_cast<std::size_t>(uniform() * packet->size()), packet->size() - 1);
  (*packet)[byte] ^= static_cast<std::uint8_t>(1u << std::min(7, static_cast<int>(uniform() * 8)));
  ++counters_.corrupted;
}

void ServoEmulator::sleep_late() {
  ++counters_.late;
  // The bus is busy with this servo until it answers: everything after it is late too.
  mutex_.unlock();
  std::this_thread::sleep_for(std::chrono::duration<double>(settings_.late_s));
  mutex_.lock();
}

void ServoEmulator::put_on_wire(const Bytes& packet) {
  // A servo sends whether or not the host reads: when the pty's buffer stays full (a client that
  // does not read), the rest of the reply is lost after 100 ms, as on a bus, instead of the
  // emulator waiting for ever; until a reply goes out whole again, later ones do not wait.
  std::size_t done = 0;
  while (done < packet.size()) {
    const ssize_t n = ::write(master_, packet.data() + done, packet.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EAGAIN) {
      pollfd p{master_, POLLOUT, 0};
      if (host_not_reading_ || ::poll(&p, 1, 100) <= 0) break;
    } else if (!(n < 0 && errno == EINTR)) {
      break;
    }
  }
  host_not_reading_ = done < packet.size();
  counters_.unread_bytes_lost += packet.size() - done;
}

void ServoEmulator::send_replies(const std::vector<Reply>& replies) {
  // Silent servos take part in nothing that goes back.
  const std::vector<Reply> sent = audible(replies);
  if (sent.empty()) return;
  std::size_t faulted = 0;
  const int kind = pick_fault(sent.size(), &faulted);
  const bool v2 = model_->protocol == Protocol::k2;
  for (std::size_t k = 0; k < sent.size(); ++k) {
    Servo& s = *sent[k].servo;
    std::uint8_t error = sent[k].error;
    if (s.state.hardware_error) error |= v2 ? kAlertBit : (s.state.hardware_error & (hw::kInputVoltage | hw::kOverheating | hw::kOverload));
    const int from = sent[k].id >= 0 ? sent[k].id : s.state.id;
    Bytes packet = encode_status(model_->protocol, static_cast<std::uint8_t>(from), error, sent[k].params);
    wait_for_wire(s, packet.size());
    bool intact = true;
    if (kind >= 0 && k == faulted) {
      if (kind == 1) {
        ++counters_.dropped;
        continue;
      }
      if (kind == 0) flip_a_bit(&packet);
      else sleep_late();  // it arrives after the host gave up on it
      intact = false;
    }
    if (intact) {
      ++counters_.replies;
      // What this reply told, for tests that check that nothing else is ever accepted.
      if (sent[k].position >= 0) s.state.last_reported = sent[k].position;
    }
    put_on_wire(packet);
  }
}

void ServoEmulator::reply(Servo& s, std::uint8_t error, const Bytes& params, std::int64_t position, int id) {
  send_replies({Reply{&s, error, params, position, id}});
}

// Fast Sync Read's answer (Protocol 2.0): one status packet from ID 0xFE whose body is, per
// servo in the order asked, its error, ID, data and a CRC-16 of the whole packet up to there, the
// last one the packet's own CRC; not byte-stuffed (the e-manual's protocol page).
void ServoEmulator::send_fast_reply(const std::vector<Reply>& replies) {
  const std::vector<Reply> sent = audible(replies);
  if (sent.empty()) return;
  std::size_t length = 1;
  for (const Reply& r : sent) length += r.params.size() + 4;
  Bytes packet = {0xFF, 0xFF, 0xFD, 0x00, kBroadcastId, static_cast<std::uint8_t>(length & 0xFF),
                  static_cast<std::uint8_t>(length >> 8), inst::kStatus};
  for (const Reply& r : sent) {
    std::uint8_t error = r.error;
    if (r.servo->state.hardware_error) error |= kAlertBit;
    packet.push_back(error);
    packet.push_back(static_cast<std::uint8_t>(r.servo->state.id));
    packet.insert(packet.end(), r.params.begin(), r.params.end());
    const std::uint16_t crc = crc16(packet.data(), packet.size());
    packet.push_back(static_cast<std::uint8_t>(crc & 0xFF));
    packet.push_back(static_cast<std::uint8_t>(crc >> 8));
  }
  // Faults as for any answer, on the one packet.
  std::size_t unused = 0;
  const int kind = pick_fault(1, &unused);
  if (kind == 1) {
    ++counters_.dropped;
    return;
  }
  wait_for_wire(*sent.front().servo, packet.size());
  if (kind == 0) {
    flip_a_bit(&packet);
  } else if (kind == 2) {
    sleep_late();
  } else {
    ++counters_.replies;
    for (const Reply& r : sent)
      if (r.position >= 0) r.servo->state.last_reported = r.position;
  }
  put_on_wire(packet);
}

void ServoEmulator::handle(const Packet& p) {
  const bool v2 = model_->protocol == Protocol::k2;
  const int a = v2 ? 2 : 1;  // bytes of an address or a length
  const Bytes& q = p.params;
  const std::uint8_t instruction_error = v2 ? 2 : 0x40, length_error = v2 ? 5 : 0x40;
  auto table_len = [&](std::size_t i) { return static_cast<std::uint16_t>(get_le(q.data() + i, a)); };
  auto position_in = [&](Servo& s, std::uint16_t address, std::uint16_t length) -> std::int64_t {
    const Entry e = model_->present_position;
    return address <= e.address && address + length >= e.address + e.size ? get(s.table, e) : -1;
  };
  auto read_reply = [&](Servo& s, std::uint16_t address, std::uint16_t length) -> Reply {
    std::uint8_t error = 0;
    Bytes data = read_table(s, address, length, &error);
    return {&s, error, std::move(data), error ? -1 : position_in(s, address, length)};
  };

  // Instructions to many servos, always sent to the broadcast ID.
  if (p.instruction == inst::kSyncWrite) {
    if (q.size() < static_cast<std::size_t>(2 * a)) return;
    const std::uint16_t address = table_len(0), length = table_len(a);
    for (std::size_t i = 2 * a; i + 1 + length <= q.size(); i += 1 + length)
      if (Servo* s = find(q[i])) write_table(*s, address, Bytes(q.begin() + i + 1, q.begin() + i + 1 + length));
    return;
  }
  if (v2 && p.instruction == inst::kBulkWrite) {
    // id, address, length, data, for each servo; no servo answers.
    std::vector<int> seen;
    for (std::size_t i = 0; i + 5 <= q.size();) {
      const int id = q[i];
      const std::uint16_t address = static_cast<std::uint16_t>(get_le(q.data() + i + 1, 2));
      const std::uint16_t length = static_cast<std::uint16_t>(get_le(q.data() + i + 3, 2));
      if (i + 5 + length > q.size()) break;
      if (std::find(seen.begin(), seen.end(), id) == seen.end()) {
        seen.push_back(id);
        if (Servo* s = find(id)) write_table(*s, address, Bytes(q.begin() + i + 5, q.begin() + i + 5 + length));
      }
      i += 5 + length;
    }
    return;
  }
  if (v2 && (p.instruction == inst::kSyncRead || (p.instruction == inst::kFastSyncRead && model_->has_fast_sync_read))) {
    if (q.size() < 4) return;
    const std::uint16_t address = table_len(0), length = table_len(2);
    std::vector<Reply> out;
    for (std::size_t i = 4; i < q.size(); ++i) {
      Servo* s = find(q[i]);
      if (!s || !answers(*s, p.instruction)) continue;  // absent servos do not answer, the ones after still do
      out.push_back(read_reply(*s, address, length));
    }
    if (p.instruction == inst::kFastSyncRead) send_fast_reply(out);
    else send_replies(out);
    return;
  }
  if (p.instruction == inst::kBulkRead && model_->has_bulk_read) {
    // Protocol 2.0: id, address, length for each servo; Protocol 1.0 (MX): 0x00, then length,
    // id, address. The answers come in the order asked; an ID counts once.
    std::vector<Reply> out;
    std::vector<int> seen;
    const std::size_t first = v2 ? 0 : 1, stride = v2 ? 5 : 3;
    for (std::size_t i = first; i + stride <= q.size(); i += stride) {
      const int id = v2 ? q[i] : q[i + 1];
      const std::uint16_t address = v2 ? static_cast<std::uint16_t>(get_le(q.data() + i + 1, 2)) : q[i + 2];
      const std::uint16_t length = v2 ? static_cast<std::uint16_t>(get_le(q.data() + i + 3, 2)) : q[i];
      if (std::find(seen.begin(), seen.end(), id) != seen.end()) continue;
      seen.push_back(id);
      Servo* s = find(id);
      if (!s || !answers(*s, p.instruction)) continue;
      out.push_back(read_reply(*s, address, length));
    }
    send_replies(out);
    return;
  }

  std::vector<Servo*> targets;
  if (p.id == kBroadcastId) {
    for (auto& s : servos_) targets.push_back(s.get());
  } else if (Servo* s = find(p.id)) {
    targets.push_back(s);
  }
  if (targets.empty()) return;
  const bool broadcast = p.id == kBroadcastId;
  // A servo answers a unicast instruction at the Status Return Level it had when it came.
  auto answer = [&](Servo& s, bool answered, std::uint8_t error, const Bytes& params = {}, std::int64_t position = -1,
                    int id = -1) {
    if (!broadcast && answered) reply(s, error, params, position, id);
  };

  switch (p.instruction) {
    case inst::kPing: {
      std::vector<Reply> out;
      for (Servo* s : targets) {
        Bytes params;
        if (v2) {
          put_le(&params, model_->model_number, 2);
          params.push_back(s->table[6]);
        }
        out.push_back({s, 0, params, -1});
      }
      send_replies(out);
      return;
    }
    case inst::kRead: {
      if (broadcast) return;
      Servo& s = *targets[0];
      if (!answers(s, p.instruction)) return;
      if (q.size() != static_cast<std::size_t>(2 * a)) return reply(s, length_error, {});
      const Reply r = read_reply(s, table_len(0), table_len(a));
      return reply(s, r.error, r.params, r.position);
    }
    case inst::kWrite:
    case inst::kRegWrite: {
      if (q.size() <= static_cast<std::size_t>(a)) {
        if (!broadcast && answers(*targets[0], p.instruction)) reply(*targets[0], length_error, {});
        return;
      }
      const std::uint16_t address = table_len(0);
      const Bytes data(q.begin() + a, q.end());
      for (Servo* s : targets) {
        const bool answered = answers(*s, p.instruction);
        const int id = s->state.id;  // an ID write is answered from the old ID
        if (p.instruction == inst::kWrite) {
          answer(*s, answered, write_table(*s, address, data), {}, -1, id);
        } else {
          // Reg Write: kept until Action, Registered Instruction set.
          s->registered = true;
          s->registered_address = address;
          s->registered_data = data;
          put(&s->table, model_->registered_instruction, 1);
          answer(*s, answered, 0);
        }
      }
      return;
    }
    case inst::kAction: {
      for (Servo* s : targets) {
        const bool answered = answers(*s, p.instruction);
        const int id = s->state.id;
        if (!s->registered) {
          answer(*s, answered, instruction_error);  // Action without a Reg Write
          continue;
        }
        s->registered = false;
        put(&s->table, model_->registered_instruction, 0);
        answer(*s, answered, write_table(*s, s->registered_address, s->registered_data), {}, -1, id);
      }
      return;
    }
    case inst::kReboot: {
      if (!v2) break;
      for (Servo* s : targets) {
        const bool answered = answers(*s, p.instruction);
        s->state.hardware_error = 0;
        s->table[model_->hardware_error_status.address] = 0;
        if (s->state.torque) ++s->state.torque_off_count;
        s->state.torque = false;
        put(&s->table, model_->torque_enable, 0);
        answer(*s, answered, 0);
      }
      return;
    }
    case inst::kClear: {
      if (!model_->has_clear) break;
      // 01 44 58 4C 22: the multi-turn count cleared, the present position brought within one
      // turn (0 to 4095); refused (Result Fail) while the servo moves. Other parameters are not
      // documented: Data Range Error here.
      static const Bytes kMultiTurn = {0x01, 0x44, 0x58, 0x4C, 0x22};
      for (Servo* s : targets) {
        const bool answered = answers(*s, p.instruction);
        if (q != kMultiTurn) {
          answer(*s, answered, 4);
          continue;
        }
        if (s->state.torque && s->state.goal != std::lround(s->state.position)) {
          answer(*s, answered, 1);
          continue;
        }
        const double turns = std::floor(std::lround(s->state.position) / 4096.0);
        s->state.position -= 4096.0 * turns;
        s->state.initial -= 4096.0 * turns;
        if (s->state.torque) {
          s->state.goal -= static_cast<std::int64_t>(4096 * turns);
          put(&s->table, model_->goal_position, static_cast<std::uint32_t>(static_cast<std::int32_t>(s->state.goal)));
        }
        put(&s->table, model_->present_position,
            static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(s->state.position))));
        answer(*s, answered, 0);
      }
      return;
    }
    default: break;
  }
  if (!broadcast && answers(*targets[0], p.instruction)) reply(*targets[0], instruction_error, {});
}

}  // namespace ijpf::dynamixel
