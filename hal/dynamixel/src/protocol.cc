#include "ijpf/dynamixel/protocol.h"

#include <stdexcept>

namespace ijpf::dynamixel {

const char* error_name_v2(std::uint8_t error) {
  switch (error & 0x7F) {
    case 0: return "";
    case 1: return "result fail";
    case 2: return "instruction error";
    case 3: return "CRC error";
    case 4: return "data range error";
    case 5: return "data length error";
    case 6: return "data limit error";
    case 7: return "access error";
  }
  return "unknown error";
}

std::string error_bits_v1(std::uint8_t error) {
  static const char* names[7] = {"input voltage", "angle limit", "overheating", "range",
                                 "checksum", "overload", "instruction"};
  std::string s;
  for (int b = 0; b < 7; ++b)
    if (error & (1u << b)) s += (s.empty() ? "" : ", ") + std::string(names[b]);
  return s;
}

std::uint16_t crc16(const std::uint8_t* data, std::size_t size, std::uint16_t crc) {
  // Bitwise: four packets of twenty bytes per control step do not need a table.
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= static_cast<std::uint16_t>(data[i]) << 8;
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x8005) : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

std::uint8_t checksum_v1(const std::uint8_t* data, std::size_t size) {
  unsigned sum = 0;
  for (std::size_t i = 0; i < size; ++i) sum += data[i];
  return static_cast<std::uint8_t>(~sum & 0xFF);
}

Bytes stuff(const Bytes& payload) {
  Bytes out;
  out.reserve(payload.size() + payload.size() / 3);
  for (std::size_t i = 0; i < payload.size(); ++i) {
    out.push_back(payload[i]);
    if (i >= 2 && payload[i] == 0xFD && payload[i - 1] == 0xFF && payload[i - 2] == 0xFF) out.push_back(0xFD);
  }
  return out;
}

Bytes unstuff(const Bytes& payload) {
  Bytes out;
  out.reserve(payload.size());
  for (std::size_t i = 0; i < payload.size(); ++i) {
    out.push_back(payload[i]);
    if (i >= 2 && i + 1 < payload.size() && payload[i] == 0xFD && payload[i - 1] == 0xFF && payload[i - 2] == 0xFF &&
        payload[i + 1] == 0xFD)
      ++i;  // the stuffed FD
  }
  return out;
}

namespace {

// GCC 12 reports vector::insert after an initializer list as out of bounds (-Warray-bounds, a
// known false positive); appending byte by byte says the same without it.
void append(Bytes* b, const Bytes& more) {
  b->reserve(b->size() + more.size());
  for (std::uint8_t x : more) b->push_back(x);
}

Bytes encode_v2(std::uint8_t id, const Bytes& body) {
  const Bytes stuffed = stuff(body);
  const std::size_t len = stuffed.size() + 2;
  if (len > 0xFFFF) throw std::invalid_argument("Dynamixel 2.0 packet longer than 65535 bytes");
  Bytes b{0xFF, 0xFF, 0xFD, 0x00, id, static_cast<std::uint8_t>(len & 0xFF), static_cast<std::uint8_t>(len >> 8)};
  append(&b, stuffed);
  const std::uint16_t crc = crc16(b.data(), b.size());
  b.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  b.push_back(static_cast<std::uint8_t>(crc >> 8));
  return b;
}

Bytes encode_v1(std::uint8_t id, const Bytes& body) {
  if (body.size() + 1 > 0xFF) throw std::invalid_argument("Dynamixel 1.0 packet longer than 255 bytes");
  Bytes b{0xFF, 0xFF, id, static_cast<std::uint8_t>(body.size() + 1)};
  append(&b, body);
  b.push_back(checksum_v1(b.data() + 2, b.size() - 2));
  return b;
}

}  // namespace

Bytes encode(Protocol p, std::uint8_t id, std::uint8_t instruction, const Bytes& params) {
  Bytes body{instruction};
  append(&body, params);
  return p == Protocol::k2 ? encode_v2(id, body) : encode_v1(id, body);
}

Bytes encode_status(Protocol p, std::uint8_t id, std::uint8_t error, const Bytes& params) {
  Bytes body;
  if (p == Protocol::k2) body.push_back(inst::kStatus);
  body.push_back(error);
  append(&body, params);
  return p == Protocol::k2 ? encode_v2(id, body) : encode_v1(id, body);
}

void put_le(Bytes* b, std::uint32_t value, int size) {
  for (int i = 0; i < size; ++i) b->push_back(static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF));
}

std::uint32_t get_le(const std::uint8_t* b, int size) {
  std::uint32_t v = 0;
  for (int i = size - 1; i >= 0; --i) v = (v << 8) | b[i];
  return v;
}

namespace {
void put_address(Protocol p, Bytes* b, std::uint16_t v) {
  if (p == Protocol::k1 && v > 0xFF) throw std::invalid_argument("Dynamixel 1.0: address or length over 255");
  put_le(b, v, p == Protocol::k2 ? 2 : 1);
}
}  // namespace

Bytes ping(Protocol p, std::uint8_t id) { return encode(p, id, inst::kPing, {}); }

Bytes read(Protocol p, std::uint8_t id, std::uint16_t address, std::uint16_t length) {
  Bytes params;
  put_address(p, &params, address);
  put_address(p, &params, length);
  return encode(p, id, inst::kRead, params);
}

Bytes write(Protocol p, std::uint8_t id, std::uint16_t address, const Bytes& data) {
  Bytes params;
  put_address(p, &params, address);
  params.insert(params.end(), data.begin(), data.end());
  return encode(p, id, inst::kWrite, params);
}

Bytes sync_read(std::uint16_t address, std::uint16_t length, const std::vector<std::uint8_t>& ids) {
  Bytes params;
  put_le(&params, address, 2);
  put_le(&params, length, 2);
  params.insert(params.end(), ids.begin(), ids.end());
  return encode(Protocol::k2, kBroadcastId, inst::kSyncRead, params);
}

Bytes sync_write(Protocol p, std::uint16_t address, std::uint16_t length,
                 const std::vector<std::pair<std::uint8_t, Bytes>>& entries) {
  Bytes params;
  put_address(p, &params, address);
  put_address(p, &params, length);
  for (const auto& [id, data] : entries) {
    if (data.size() != length) throw std::invalid_argument("sync write: data of servo " + std::to_string(id) + " is not " + std::to_string(length) + " bytes");
    params.push_back(id);
    params.insert(params.end(), data.begin(), data.end());
  }
  return encode(p, kBroadcastId, inst::kSyncWrite, params);
}

// --- Parser ----------------------------------------------------------------------------------

void Parser::feed(const std::uint8_t* data, std::size_t size) { buffer_.insert(buffer_.end(), data, data + size); }

void Parser::clear() {
  counters_.skipped_bytes += buffer_.size();
  buffer_.clear();
}

void Parser::skip(std::size_t n) {
  counters_.skipped_bytes += n;
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n));
}

std::optional<Packet> Parser::next() { return protocol_ == Protocol::k2 ? next_v2() : next_v1(); }

std::optional<Packet> Parser::next_v2() {
  for (;;) {
    // Hunt for FF FF FD 00.
    std::size_t i = 0;
    while (i + 4 <= buffer_.size() &&
           !(buffer_[i] == 0xFF && buffer_[i + 1] == 0xFF && buffer_[i + 2] == 0xFD && buffer_[i + 3] == 0x00))
      ++i;
    if (i + 4 > buffer_.size()) {
      // Keep a possible header start (up to 3 bytes) for the next feed.
      const std::size_t keep = std::min<std::size_t>(buffer_.size(), 3);
      if (buffer_.size() > keep) skip(buffer_.size() - keep);
      return std::nullopt;
    }
    if (i) skip(i);
    if (buffer_.size() < 7) return std::nullopt;
    const std::uint8_t id = buffer_[4];
    const std::size_t len = buffer_[5] | (static_cast<std::size_t>(buffer_[6]) << 8);
    // ID 0xFD (and 0xFF) cannot be a device; LEN is at least INST + CRC.
    if (id == 0xFD || id == 0xFF || len < 3 || len > max_length_) {
      ++counters_.malformed;
      skip(1);
      continue;
    }
    if (buffer_.size() < 7 + len) return std::nullopt;
    Bytes frame(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(7 + len));
    const std::uint16_t crc = crc16(frame.data(), frame.size() - 2);
    const std::uint16_t sent = frame[frame.size() - 2] | (frame[frame.size() - 1] << 8);
    if (crc != sent) {
      ++counters_.crc_errors;
      skip(1);
      continue;
    }
    const Bytes body = unstuff(Bytes(frame.begin() + 7, frame.end() - 2));
    Packet p;
    p.id = id;
    p.instruction = body[0];
    std::size_t first = 1;
    if (p.instruction == inst::kStatus) {
      if (body.size() < 2) {
        ++counters_.malformed;
        skip(1);
        continue;
      }
      p.error = body[1];
      first = 2;
    }
    p.params.assign(body.begin() + static_cast<std::ptrdiff_t>(first), body.end());
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(frame.size()));
    ++counters_.packets;
    return p;
  }
}

std::optional<Packet> Parser::next_v1() {
  for (;;) {
    std::size_t i = 0;
    // FF FF then an ID that is not FF (FF FF FF ... : the header starts one later).
    while (i + 3 <= buffer_.size() && !(buffer_[i] == 0xFF && buffer_[i + 1] == 0xFF && buffer_[i + 2] != 0xFF)) ++i;
    if (i + 3 > buffer_.size()) {
      const std::size_t keep = std::min<std::size_t>(buffer_.size(), 2);
      if (buffer_.size() > keep) skip(buffer_.size() - keep);
      return std::nullopt;
    }
    if (i) skip(i);
    if (buffer_.size() < 4) return std::nullopt;
    const std::uint8_t id = buffer_[2];
    const std::size_t len = buffer_[3];
    if (id == 0xFF || len < 2 || len > max_length_) {
      ++counters_.malformed;
      skip(1);
      continue;
    }
    if (buffer_.size() < 4 + len) return std::nullopt;
    Bytes frame(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(4 + len));
    if (checksum_v1(frame.data() + 2, frame.size() - 3) != frame.back()) {
      ++counters_.crc_errors;
      skip(1);
      continue;
    }
    Packet p;
    p.id = id;
    p.instruction = frame[4];
    p.error = frame[4];  // a status packet's error byte sits where an instruction would
    p.params.assign(frame.begin() + 5, frame.end() - 1);
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(frame.size()));
    ++counters_.packets;
    return p;
  }
}

}  // namespace ijpf::dynamixel
