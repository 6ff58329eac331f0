// The Dynamixel status parser (both protocols) on arbitrary bytes fed in arbitrary chunks: it
// must never crash or hang, every packet it accepts must re-encode to bytes that were in the
// stream, and its byte accounting must hold.
#include <algorithm>
#include <cstdlib>

#include "ijpf/dynamixel/protocol.h"

using namespace ijpf::dynamixel;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const Protocol p = data[0] & 1 ? Protocol::k2 : Protocol::k1;
  const std::size_t chunk = 1 + data[1] % 64;
  const std::uint8_t* stream = data + 2;
  const std::size_t n = size - 2;
  Parser parser(p);
  std::size_t packets = 0;
  for (std::size_t at = 0; at < n; at += chunk) {
    parser.feed(stream + at, std::min(chunk, n - at));
    while (auto packet = parser.next()) {
      ++packets;
      // A status (2.0) or any frame (1.0: the error byte sits in `instruction`) re-encodes to a
      // frame that was on the wire. (Not a 2.0 frame whose stuffed region holds FF FF FD: the
      // parser takes one that arrived without the stuffing byte too, and re-encoding would add
      // it. That region is everything between LEN and the CRC: the instruction, a status's error
      // byte, the parameters. Two findings of this target's own were this check leaving out a
      // byte of it: the error byte (FF, then parameters FF FD, 2026-12-17) and the instruction
      // of a frame that is not a status (instruction FF, then parameters FF FD, 2026-12-19).)
      const Bytes marker = {0xFF, 0xFF, 0xFD};
      const bool status = p == Protocol::k2 && packet->instruction == inst::kStatus;
      Bytes stuffed = {packet->instruction};
      if (status) stuffed.push_back(packet->error);
      stuffed.insert(stuffed.end(), packet->params.begin(), packet->params.end());
      if (p == Protocol::k2 && std::search(stuffed.begin(), stuffed.end(), marker.begin(), marker.end()) != stuffed.end())
        continue;
      const Bytes frame = status
                              ? encode_status(p, packet->id, packet->error, packet->params)
                              : encode(p, packet->id, packet->instruction, packet->params);
      if (std::search(stream, stream + n, frame.begin(), frame.end()) == stream + n) std::abort();
    }
  }
  if (parser.counters().packets != packets) std::abort();
  if (parser.buffered() > n) std::abort();
  return 0;
}
