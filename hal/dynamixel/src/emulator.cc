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
};

struct ServoEmulator::Reply {
  Servo* servo;
  std::uint8_t error;
  Bytes params;
  std::int64_t position;  // the present position the reply tells, -1 if none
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
bool overlaps(std::uint16_t address, std::size_t length, Entry e) {
  return e.ok() && address < e.address + e.size && e.address < address + length;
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

  for (int id : settings_.ids) {
    auto s = std::make_unique<Servo>();
    s->state.id = id;
    s->table.assign(model_->table_size, 0);
    Bytes& t = s->table;
    put(&t, model_->model_number_entry, model_->model_number);
    if (model_->protocol == Protocol::k2) {
      t[6] = 46;  // firmware version
      t[7] = static_cast<std::uint8_t>(id);
      t[8] = baud_register(*model_, settings_.baud);
      t[9] = 250;  // return delay, 2 us units
      put(&t, model_->operating_mode, 3);
      put(&t, model_->current_limit, 1193);
      put(&t, model_->max_position_limit, 4095);
      put(&t, model_->min_position_limit, 0);
      put(&t, model_->goal_current, 1193);
      t[146] = 35;  // present temperature, degrees C
    } else {
      t[2] = 36;  // firmware version
      t[3] = static_cast<std::uint8_t>(id);
      t[4] = baud_register(*model_, settings_.baud);
      t[5] = 250;
      put(&t, model_->cw_angle_limit, 0);
      put(&t, model_->ccw_angle_limit, static_cast<std::uint32_t>(model_->max_count));
      put(&t, model_->max_torque, 1023);
      put(&t, model_->torque_limit, 1023);
      t[43] = 35;
    }
    const auto init = settings_.initial_positions.find(id);
    s->state.position = init != settings_.initial_positions.end() ? init->second : (model_->max_count + 1) / 2;
    s->state.initial = s->state.position;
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
  for (auto& sp : servos_) {
    Servo& s = *sp;
    if (s.state.torque) {
      const std::int64_t v = get(s.table, model_->protocol == Protocol::k2 ? model_->profile_velocity : model_->moving_speed);
      const double speed = v > 0 ? std::min(v * model_->velocity_unit_rpm * 2 * M_PI / 60, model_->max_speed_rad_s)
                                 : model_->max_speed_rad_s;
      const double step = speed * counts_per_rad * dt;
      const double d = s.state.goal - s.state.position;
      s.state.position = std::abs(d) <= step ? static_cast<double>(s.state.goal) : s.state.position + std::copysign(step, d);
    }
    put(&s.table, model_->present_position, static_cast<std::uint32_t>(std::lround(s.state.position)));
    // The horn spring's torque, counter-clockwise (increasing counts) positive, in the units of
    // the model's load register (ServoModel: current or 0.1% of stall torque, bit 10 clockwise).
    const double torque = settings_.load_nm_per_rad * (s.state.position - s.state.initial) / counts_per_rad;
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
  parser_->feed(buf, static_cast<std::size_t>(n));
  const std::uint64_t bad0 = parser_->counters().crc_errors + parser_->counters().malformed;
  while (auto pkt = parser_->next()) {
    if (model_->protocol == Protocol::k2 && pkt->instruction == inst::kStatus) continue;
    ++counters_.requests;
    handle(*pkt);
  }
  counters_.bad_frames += parser_->counters().crc_errors + parser_->counters().malformed - bad0;
}

Bytes ServoEmulator::read_table(Servo& s, std::uint16_t address, std::uint16_t length) {
  return Bytes(s.table.begin() + address, s.table.begin() + address + length);
}

std::uint8_t ServoEmulator::write_table(Servo& s, std::uint16_t address, const Bytes& data) {
  const bool v2 = model_->protocol == Protocol::k2;
  // Error codes as each protocol reports them.
  const std::uint8_t access = v2 ? 7 : 0x40, limit = v2 ? 6 : 0x02, range = v2 ? 4 : 0x08;
  if (address + data.size() > s.table.size()) return range;
  if (v2 && address < model_->ram_start && s.state.torque) return access;  // EEPROM, torque on
  if (v2 && address + data.size() > 120 && address < 228 && !(address >= 116 && address + data.size() <= 120))
    return access;  // the read-only block from Moving (122) on
  Bytes t = s.table;
  std::copy(data.begin(), data.end(), t.begin() + address);
  if (overlaps(address, data.size(), model_->goal_position)) {
    const std::int64_t g = get(t, model_->goal_position);
    const std::int64_t lo = get(t, v2 ? model_->min_position_limit : model_->cw_angle_limit);
    const std::int64_t hi = get(t, v2 ? model_->max_position_limit : model_->ccw_angle_limit);
    if (g < lo || g > hi) return limit;
  }
  s.table = std::move(t);
  if (overlaps(address, data.size(), model_->torque_enable)) {
    const bool on = get(s.table, model_->torque_enable) != 0;
    if (on && s.state.hardware_error) {
      put(&s.table, model_->torque_enable, 0);  // a servo in shutdown stays off until rebooted
    } else if (on != s.state.torque) {
      s.state.torque = on;
      ++(on ? s.state.torque_on_count : s.state.torque_off_count);
      if (on) {  // the XM430 takes the present position as its goal when torque comes on
        s.state.goal = std::lround(s.state.position);
        put(&s.table, model_->goal_position, static_cast<std::uint32_t>(s.state.goal));
      }
    }
  }
  if (overlaps(address, data.size(), model_->goal_position)) s.state.goal = get(s.table, model_->goal_position);
  return 0;
}

void ServoEmulator::send_replies(const std::vector<Reply>& replies) {
  // Silent servos take part in nothing that goes back.
  std::vector<Reply> sent;
  for (const Reply& r : replies) {
    if (std::find(settings_.silent_ids.begin(), settings_.silent_ids.end(), r.servo->state.id) != settings_.silent_ids.end()) {
      ++counters_.silent;
      continue;
    }
    sent.push_back(r);
  }
  if (sent.empty()) return;
  int faulted = -1, kind = -1;
  if (settings_.fault_rate > 0 && uniform() < settings_.fault_rate) {
    std::vector<int> kinds;
    if (settings_.fault_corrupt) kinds.push_back(0);
    if (settings_.fault_drop) kinds.push_back(1);
    if (settings_.fault_late) kinds.push_back(2);
    if (!kinds.empty()) {
      faulted = std::min<int>(static_cast<int>(uniform() * sent.size()), static_cast<int>(sent.size()) - 1);
      kind = kinds[std::min<std::size_t>(static_cast<std::size_t>(uniform() * kinds.size()), kinds.size() - 1)];
      ++counters_.faulted_requests;
    }
  }
  const bool v2 = model_->protocol == Protocol::k2;
  for (std::size_t k = 0; k < sent.size(); ++k) {
    Servo& s = *sent[k].servo;
    std::uint8_t error = sent[k].error;
    if (s.state.hardware_error) error |= v2 ? kAlertBit : (s.state.hardware_error & (hw::kInputVoltage | hw::kOverheating | hw::kOverload));
    Bytes packet = encode_status(model_->protocol, static_cast<std::uint8_t>(s.state.id), error, sent[k].params);
    bool intact = true;
    if (static_cast<int>(k) == faulted) {
      if (kind == 0) {
        const std::size_t byte = std::min<std::size_t>(static_cast<std::size_t>(uniform() * packet.size()), packet.size() - 1);
        packet[byte] ^= static_cast<std::uint8_t>(1u << std::min(7, static_cast<int>(uniform() * 8)));
        ++counters_.corrupted;
        intact = false;
      } else if (kind == 1) {
        ++counters_.dropped;
        continue;
      } else {
        ++counters_.late;
        // The bus is busy with this servo until it answers: everything after it is late too.
        mutex_.unlock();
        std::this_thread::sleep_for(std::chrono::duration<double>(settings_.late_s));
        mutex_.lock();
        intact = false;  // it arrives after the host gave up on it
      }
    }
    if (intact) {
      ++counters_.replies;
      // What this reply told, for tests that check that nothing else is ever accepted.
      if (sent[k].position >= 0) s.state.last_reported = sent[k].position;
    }
    std::size_t done = 0;
    while (done < packet.size()) {
      const ssize_t n = ::write(master_, packet.data() + done, packet.size() - done);
      if (n > 0) done += static_cast<std::size_t>(n);
      else if (errno != EAGAIN && errno != EINTR) break;
    }
  }
}

void ServoEmulator::reply(Servo& s, std::uint8_t error, const Bytes& params, std::int64_t position) {
  send_replies({Reply{&s, error, params, position}});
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

  if (p.instruction == inst::kSyncWrite) {
    if (q.size() < static_cast<std::size_t>(2 * a)) return;
    const std::uint16_t address = table_len(0), length = table_len(a);
    for (std::size_t i = 2 * a; i + 1 + length <= q.size(); i += 1 + length)
      if (Servo* s = find(q[i])) write_table(*s, address, Bytes(q.begin() + i + 1, q.begin() + i + 1 + length));
    return;
  }
  if (v2 && p.instruction == inst::kSyncRead) {
    if (q.size() < 4) return;
    const std::uint16_t address = table_len(0), length = table_len(2);
    std::vector<Reply> out;
    for (std::size_t i = 4; i < q.size(); ++i) {
      Servo* s = find(q[i]);
      if (!s) continue;  // absent servos do not answer, and the ones after still do
      if (address + length > s->table.size()) out.push_back({s, 7, {}, -1});
      else out.push_back({s, 0, read_table(*s, address, length), position_in(*s, address, length)});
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
      if (q.size() != static_cast<std::size_t>(2 * a)) return reply(s, length_error, {});
      const std::uint16_t address = table_len(0), length = table_len(a);
      if (address + length > s.table.size()) return reply(s, v2 ? 7 : 0x08, {});
      return reply(s, 0, read_table(s, address, length), position_in(s, address, length));
    }
    case inst::kWrite: {
      if (q.size() <= static_cast<std::size_t>(a)) {
        if (!broadcast) reply(*targets[0], length_error, {});
        return;
      }
      const std::uint16_t address = table_len(0);
      const Bytes data(q.begin() + a, q.end());
      for (Servo* s : targets) {
        const std::uint8_t e = write_table(*s, address, data);
        if (!broadcast) reply(*s, e, {});
      }
      return;
    }
    case inst::kReboot: {
      if (!v2) break;
      for (Servo* s : targets) {
        s->state.hardware_error = 0;
        s->table[model_->hardware_error_status.address] = 0;
        if (s->state.torque) ++s->state.torque_off_count;
        s->state.torque = false;
        put(&s->table, model_->torque_enable, 0);
        if (!broadcast) reply(*s, 0, {});
      }
      return;
    }
    default: break;
  }
  if (!broadcast) reply(*targets[0], instruction_error, {});
}

}  // namespace ijpf::dynamixel
