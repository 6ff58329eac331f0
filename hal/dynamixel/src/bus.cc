#include "ijpf/dynamixel/bus.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace ijpf::dynamixel {
namespace {

using Clock = std::chrono::steady_clock;
using hal::Status;

std::string ms(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f ms", s * 1e3);
  return b;
}

std::string id_list(const std::vector<std::uint8_t>& ids) {
  std::string s;
  for (auto id : ids) s += (s.empty() ? "" : ", ") + std::to_string(id);
  return s;
}

// Protocol 1.0 error bits that mean the servo is in trouble (input voltage, overheating,
// overload) rather than that it refused the instruction.
constexpr std::uint8_t kV1HardwareBits = 0x01 | 0x04 | 0x20;

}  // namespace

Bus::Bus(ByteLink* port, Protocol protocol, BusSettings settings)
    : port_(port), protocol_(protocol), settings_(settings), parser_(protocol) {}

void Bus::drain() {
  // Wait until the line has been quiet for one timeout, so that a late reply to the failed
  // attempt cannot be taken for the answer to the next one.
  std::uint8_t buf[256];
  const auto give_up = Clock::now() + std::chrono::duration<double>(20 * settings_.timeout_s);
  while (Clock::now() < give_up && port_->read(buf, sizeof buf, settings_.timeout_s) > 0) {
  }
  parser_.clear();
  port_->flush();
}

Status Bus::attempt(const Bytes& packet, const std::vector<std::uint8_t>& ids, int length, std::vector<Packet>* replies,
                    const std::string& what) {
  ++counters_.attempts;
  parser_.clear();
  port_->flush();
  port_->write(packet.data(), packet.size());
  replies->assign(ids.size(), Packet{});
  std::vector<bool> got(ids.size(), false);
  std::size_t count = 0;
  const auto corrupt0 = parser_.counters().crc_errors + parser_.counters().malformed;
  bool unexpected = false;
  // The request's and the replies' bytes at the baud (a status packet is 11 bytes and its
  // parameters in Protocol 2.0, 6 and its parameters in 1.0), then the timeout.
  const std::size_t reply_bytes = ids.size() * ((protocol_ == Protocol::k2 ? 11 : 6) + static_cast<std::size_t>(std::max(length, 0)));
  const double window =
      settings_.timeout_s + (settings_.baud > 0 ? 10.0 * static_cast<double>(packet.size() + reply_bytes) / settings_.baud : 0.0);
  const auto deadline = Clock::now() + std::chrono::duration<double>(window);
  std::uint8_t buf[512];
  for (;;) {
    while (auto p = parser_.next()) {
      if (protocol_ == Protocol::k2 && p->instruction != inst::kStatus) {  // an echo of an instruction
        ++counters_.unexpected;
        unexpected = true;
        continue;
      }
      const auto it = std::find(ids.begin(), ids.end(), p->id);
      const std::size_t k = static_cast<std::size_t>(it - ids.begin());
      if (it == ids.end() || got[k] || (length >= 0 && p->params.size() != static_cast<std::size_t>(length))) {
        ++counters_.unexpected;
        unexpected = true;
        continue;
      }
      got[k] = true;
      (*replies)[k] = std::move(*p);
      ++count;
    }
    if (count == ids.size()) break;
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left <= 0) break;
    const std::size_t n = port_->read(buf, sizeof buf, left);
    parser_.feed(buf, n);
  }
  const auto corrupt = parser_.counters().crc_errors + parser_.counters().malformed - corrupt0;
  counters_.corrupt += corrupt;
  if (count < ids.size()) {
    std::vector<std::uint8_t> missing;
    for (std::size_t k = 0; k < ids.size(); ++k)
      if (!got[k]) missing.push_back(ids[k]);
    ++counters_.timeouts;
    std::string m = port_->path() + ": " + what + ": no valid reply from servo " + id_list(missing) + " within " +
                    ms(window);
    if (corrupt) m += " (" + std::to_string(corrupt) + " corrupt frame" + (corrupt > 1 ? "s" : "") + " dropped)";
    else if (unexpected) m += " (unexpected replies dropped)";
    return Status::Error(Status::Code::kTimeout, m);
  }
  // Every servo answered: what did they say?
  Status result = Status::Ok();
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const Packet& p = (*replies)[k];
    const std::uint8_t e = protocol_ == Protocol::k2 ? p.error : p.instruction;
    if (!e) continue;
    if (protocol_ == Protocol::k2 && (e & 0x7F)) {
      ++counters_.status_errors;
      return Status::Error(Status::Code::kFailed, port_->path() + ": servo " + std::to_string(p.id) + " refused " + what +
                                                      ": " + error_name_v2(e));
    }
    if (protocol_ == Protocol::k1 && (e & ~kV1HardwareBits)) {
      ++counters_.status_errors;
      return Status::Error(Status::Code::kFailed, port_->path() + ": servo " + std::to_string(p.id) + " refused " + what +
                                                      ": " + error_bits_v1(static_cast<std::uint8_t>(e & ~kV1HardwareBits)));
    }
    ++counters_.alerts;
    if (result.ok())
      result = Status::Error(Status::Code::kHardwareError,
                             port_->path() + ": servo " + std::to_string(p.id) + " reports a hardware error" +
                                 (protocol_ == Protocol::k1 ? ": " + error_bits_v1(e) : std::string()));
  }
  return result;
}

Status Bus::transact(const Bytes& packet, const std::vector<std::uint8_t>& ids, int length, std::vector<Packet>* replies,
                     const std::string& what) {
  ++counters_.transactions;
  Status st;
  for (int a = 0; a <= settings_.retries; ++a) {
    try {
      st = attempt(packet, ids, length, replies, what);
    } catch (const SerialError& e) {
      ++counters_.failed;
      return Status::Error(Status::Code::kFailed, e.what());
    }
    if (st.code != Status::Code::kTimeout) return st;
    ++counters_.failed_attempts;
    drain();
  }
  ++counters_.failed;
  return st;
}

Status Bus::ping(std::uint8_t id, std::uint16_t* model_number) {
  std::vector<Packet> r;
  const int len = protocol_ == Protocol::k2 ? 3 : 0;
  Status st = transact(dynamixel::ping(protocol_, id), {id}, len, &r, "ping");
  if (model_number && (st.ok() || st.code == Status::Code::kHardwareError)) {
    if (protocol_ == Protocol::k2) {
      *model_number = static_cast<std::uint16_t>(get_le(r[0].params.data(), 2));
    } else {
      Bytes d;
      const Status s2 = read(id, 0, 2, &d);
      if (!s2.ok() && s2.code != Status::Code::kHardwareError) return s2;
      *model_number = static_cast<std::uint16_t>(get_le(d.data(), 2));
    }
  }
  return st;
}

Status Bus::read(std::uint8_t id, std::uint16_t address, std::uint16_t length, Bytes* data) {
  std::vector<Packet> r;
  Status st = transact(dynamixel::read(protocol_, id, address, length), {id}, length, &r,
                       "read of " + std::to_string(length) + " bytes at " + std::to_string(address));
  if (st.ok() || st.code == Status::Code::kHardwareError) *data = r[0].params;
  return st;
}

Status Bus::write(std::uint8_t id, std::uint16_t address, const Bytes& data) {
  std::vector<Packet> r;
  return transact(dynamixel::write(protocol_, id, address, data), {id}, 0, &r, "write at " + std::to_string(address));
}

Status Bus::sync_read(const std::vector<std::uint8_t>& ids, std::uint16_t address, std::uint16_t length,
                      std::vector<Bytes>* data) {
  data->assign(ids.size(), Bytes{});
  if (protocol_ == Protocol::k1) {
    Status worst = Status::Ok();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      Status st = read(ids[k], address, length, &(*data)[k]);
      if (st.code == Status::Code::kHardwareError) {
        if (worst.ok()) worst = st;
        continue;
      }
      if (!st.ok()) return st;
    }
    return worst;
  }
  std::vector<Packet> r;
  Status st = transact(dynamixel::sync_read(address, length, ids), ids, length, &r,
                       "sync read at " + std::to_string(address));
  if (st.ok() || st.code == Status::Code::kHardwareError)
    for (std::size_t k = 0; k < ids.size(); ++k) (*data)[k] = r[k].params;
  return st;
}

Status Bus::sync_write(std::uint16_t address, std::uint16_t length,
                       const std::vector<std::pair<std::uint8_t, Bytes>>& entries) {
  try {
    const Bytes p = dynamixel::sync_write(protocol_, address, length, entries);
    port_->write(p.data(), p.size());
  } catch (const SerialError& e) {
    return Status::Error(Status::Code::kFailed, e.what());
  }
  return Status::Ok();
}

void Bus::broadcast_torque_off(std::uint16_t torque_address) {
  try {
    const Bytes p = dynamixel::write(protocol_, kBroadcastId, torque_address, {0});
    port_->write(p.data(), p.size());
  } catch (const SerialError&) {
    // The port is gone: nothing more can be said to the servos.
  }
}

}  // namespace ijpf::dynamixel
