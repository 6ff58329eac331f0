// Transactions on a Dynamixel bus: one instruction out, the status packets it asks for back,
// within a timeout, retried a bounded number of times. A reply is accepted only if its CRC (or
// checksum) holds, it comes from the ID asked, and its length is the one asked for; anything
// else is a fault, counted, and never handed on as data.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ijpf/dynamixel/protocol.h"
#include "ijpf/dynamixel/serial_port.h"
#include "ijpf/hal/hand.h"

namespace ijpf::dynamixel {

struct BusSettings {
  // How long the replies of one instruction may take beyond their bytes' time on the wire: at
  // `baud` (10 bits a byte), the request and every reply it asks for are added to it, as
  // ROBOTIS's SDK does (a 4-servo SyncRead of 10 bytes each is 18 ms of bytes at 57600 baud).
  double timeout_s = 0.02;
  int retries = 1;          // further attempts after a failed one
  int baud = 0;             // 0: no bytes' time added
};

struct BusCounters {
  std::uint64_t transactions = 0;   // instructions that expected replies
  std::uint64_t attempts = 0;
  std::uint64_t failed_attempts = 0;  // timeout, corrupt or unexpected reply
  std::uint64_t timeouts = 0;       // attempts that ended without every reply
  std::uint64_t corrupt = 0;        // frames dropped for a failed CRC or checksum, or malformed
  std::uint64_t unexpected = 0;     // good frames from the wrong ID or of the wrong length
  std::uint64_t failed = 0;         // transactions that failed after every retry
  std::uint64_t alerts = 0;         // replies with the hardware alert bit (or 1.0 error bits)
  std::uint64_t status_errors = 0;  // replies refusing the instruction (range, access, ...)
};

class Bus {
 public:
  Bus(ByteLink* port, Protocol protocol, BusSettings settings);

  Protocol protocol() const { return protocol_; }
  const std::string& port_name() const { return port_->path(); }
  const BusCounters& counters() const { return counters_; }
  const BusSettings& settings() const { return settings_; }

  // kOk, kTimeout (no answer, naming the ID), kFailed (refused) or kHardwareError (the reply
  // carries the alert bit: the data is still filled in). Protocol 1.0 pings return no model
  // number; it is read from address 0.
  hal::Status ping(std::uint8_t id, std::uint16_t* model_number);
  hal::Status read(std::uint8_t id, std::uint16_t address, std::uint16_t length, Bytes* data);
  hal::Status write(std::uint8_t id, std::uint16_t address, const Bytes& data);
  // One SyncRead (Protocol 2.0); on Protocol 1.0, a Read per servo. data[i] belongs to ids[i].
  hal::Status sync_read(const std::vector<std::uint8_t>& ids, std::uint16_t address, std::uint16_t length,
                        std::vector<Bytes>* data);
  // One SyncWrite; no servo answers it.
  hal::Status sync_write(std::uint16_t address, std::uint16_t length,
                         const std::vector<std::pair<std::uint8_t, Bytes>>& entries);
  // Torque off on every servo at once (broadcast write, no reply): the last word on any exit.
  void broadcast_torque_off(std::uint16_t torque_address);

 private:
  // Sends `packet` and collects one status from each of `ids` (any order). `length` is the
  // parameter count expected of each reply (-1: any).
  hal::Status transact(const Bytes& packet, const std::vector<std::uint8_t>& ids, int length, std::vector<Packet>* replies,
                       const std::string& what);
  hal::Status attempt(const Bytes& packet, const std::vector<std::uint8_t>& ids, int length, std::vector<Packet>* replies,
                      const std::string& what);
  void drain();

  ByteLink* port_;
  Protocol protocol_;
  BusSettings settings_;
  Parser parser_;
  BusCounters counters_;
};

}  // namespace ijpf::dynamixel
