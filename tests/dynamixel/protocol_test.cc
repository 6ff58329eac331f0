// The Dynamixel codecs against the ROBOTIS e-manual's worked examples, byte for byte, and
// against streams of garbage and corrupted packets.
#include <gtest/gtest.h>

#include <random>

#include "ijpf/dynamixel/protocol.h"

namespace ijpf::dynamixel {
namespace {

std::vector<Packet> parse_all(Protocol p, const Bytes& stream, std::size_t chunk = 0) {
  Parser parser(p);
  std::vector<Packet> out;
  if (!chunk) chunk = stream.size();
  for (std::size_t i = 0; i < stream.size(); i += chunk) {
    parser.feed(stream.data() + i, std::min(chunk, stream.size() - i));
    while (auto pkt = parser.next()) out.push_back(*pkt);
  }
  return out;
}

// --- Protocol 2.0: e-manual examples -------------------------------------------------------

TEST(Protocol2, PingOfId1EndsIn194E) {
  EXPECT_EQ(ping(Protocol::k2, 1), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
}

TEST(Protocol2, PingStatusGivesModelAndFirmware) {
  // ID 1 answers: model number 1030 (0x0406, XM430-W210), firmware 0x26.
  const Bytes status{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D};
  EXPECT_EQ(encode_status(Protocol::k2, 1, 0, {0x06, 0x04, 0x26}), status);
  const auto p = parse_all(Protocol::k2, status);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].id, 1);
  EXPECT_EQ(p[0].instruction, inst::kStatus);
  EXPECT_EQ(p[0].error, 0);
  EXPECT_EQ(get_le(p[0].params.data(), 2), 1030u);
  EXPECT_EQ(p[0].params[2], 0x26);
}

TEST(Protocol2, ReadPresentPosition) {
  // Read 4 bytes at 132 (Present Position) of ID 1; the status says 166.
  EXPECT_EQ(read(Protocol::k2, 1, 132, 4),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15}));
  const Bytes status{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55, 0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
  const auto p = parse_all(Protocol::k2, status);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(get_le(p[0].params.data(), 4), 166u);
}

TEST(Protocol2, WriteGoalPosition) {
  // Write 512 to 116 (Goal Position) of ID 1, and its status.
  Bytes data;
  put_le(&data, 512, 4);
  EXPECT_EQ(write(Protocol::k2, 1, 116, data),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x74, 0x00, 0x00, 0x02, 0x00, 0x00, 0xCA, 0x89}));
  EXPECT_EQ(encode_status(Protocol::k2, 1, 0, {}), (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x00, 0xA1, 0x0C}));
}

TEST(Protocol2, SyncReadOfTwoServos) {
  EXPECT_EQ(sync_read(132, 4, {1, 2}),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04, 0x00, 0x01, 0x02, 0xCE, 0xFA}));
  // Both answers back to back: 166 from ID 1, 2079 from ID 2.
  const Bytes replies{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55, 0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0,
                      0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x08, 0x00, 0x55, 0x00, 0x1F, 0x08, 0x00, 0x00, 0xBA, 0xBE};
  for (std::size_t chunk : {1, 3, 7, 30}) {
    const auto p = parse_all(Protocol::k2, replies, chunk);
    ASSERT_EQ(p.size(), 2u) << "chunk " << chunk;
    EXPECT_EQ(p[0].id, 1);
    EXPECT_EQ(get_le(p[0].params.data(), 4), 166u);
    EXPECT_EQ(p[1].id, 2);
    EXPECT_EQ(get_le(p[1].params.data(), 4), 2079u);
  }
}

TEST(Protocol2, SyncWriteOfTwoServos) {
  // Goal Position 150 to ID 1 and 170 to ID 2.
  Bytes a, b;
  put_le(&a, 150, 4);
  put_le(&b, 170, 4);
  EXPECT_EQ(sync_write(Protocol::k2, 116, 4, {{1, a}, {2, b}}),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x11, 0x00, 0x83, 0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00, 0x00,
                   0x02, 0xAA, 0x00, 0x00, 0x00, 0x82, 0x87}));
  EXPECT_THROW(sync_write(Protocol::k2, 116, 4, {{1, Bytes{1, 2}}}), std::invalid_argument);
}

TEST(Protocol2, Crc16OfTheCheckString) {
  // CRC-16/BUYPASS (polynomial 0x8005, init 0, no reflection): the catalogue's check value of
  // "123456789" is 0xFEE8.
  const std::string s = "123456789";
  EXPECT_EQ(crc16(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0xFEE8);
}

// --- Byte stuffing -------------------------------------------------------------------------

TEST(Protocol2, StuffingBothWays) {
  EXPECT_EQ(stuff({0xFF, 0xFF, 0xFD}), (Bytes{0xFF, 0xFF, 0xFD, 0xFD}));
  EXPECT_EQ(unstuff({0xFF, 0xFF, 0xFD, 0xFD}), (Bytes{0xFF, 0xFF, 0xFD}));
  EXPECT_EQ(stuff({0x01, 0xFF, 0xFF, 0xFD, 0x02, 0xFF, 0xFF, 0xFD}),
            (Bytes{0x01, 0xFF, 0xFF, 0xFD, 0xFD, 0x02, 0xFF, 0xFF, 0xFD, 0xFD}));
  EXPECT_EQ(stuff({0xFF, 0xFD, 0xFF}), (Bytes{0xFF, 0xFD, 0xFF}));  // no FF FF FD: unchanged
  EXPECT_EQ(stuff({0xFF, 0xFF, 0xFF, 0xFD}), (Bytes{0xFF, 0xFF, 0xFF, 0xFD, 0xFD}));
  std::mt19937 gen(5);
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes b(gen() % 40);
    for (auto& x : b) x = std::array<std::uint8_t, 4>{0xFF, 0xFD, 0x00, 0x55}[gen() % 4];
    const Bytes s = stuff(b);
    EXPECT_EQ(unstuff(s), b);
    for (std::size_t i = 0; i + 3 < s.size(); ++i)  // never a header inside a stuffed payload
      EXPECT_FALSE(s[i] == 0xFF && s[i + 1] == 0xFF && s[i + 2] == 0xFD && s[i + 3] != 0xFD);
  }
}

TEST(Protocol2, StuffedPacketLengthCountsTheExtraByte) {
  // Writing FF FF FD 00 to 116: LEN is 3 (INST, CRC) + 2 (address) + 5 (the data, stuffed).
  const Bytes p = write(Protocol::k2, 1, 116, {0xFF, 0xFF, 0xFD, 0x00});
  EXPECT_EQ(p[5] | (p[6] << 8), 3 + 2 + 5);
  const auto got = parse_all(Protocol::k2, p);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].instruction, inst::kWrite);
  EXPECT_EQ(got[0].params, (Bytes{0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00}));
}

// --- Protocol 1.0: e-manual examples -------------------------------------------------------

TEST(Protocol1, PingReadWriteAndStatus) {
  EXPECT_EQ(ping(Protocol::k1, 1), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}));
  // Read 1 byte at 43 (Present Temperature) of ID 1; the status says 32 degrees.
  EXPECT_EQ(read(Protocol::k1, 1, 43, 1), (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x2B, 0x01, 0xCC}));
  const Bytes status{0xFF, 0xFF, 0x01, 0x03, 0x00, 0x20, 0xDB};
  EXPECT_EQ(encode_status(Protocol::k1, 1, 0, {0x20}), status);
  const auto p = parse_all(Protocol::k1, status);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].id, 1);
  EXPECT_EQ(p[0].error, 0);
  EXPECT_EQ(p[0].params, Bytes{0x20});
  // Set the ID to 1 by broadcast: write 1 to address 3.
  EXPECT_EQ(write(Protocol::k1, kBroadcastId, 3, {1}), (Bytes{0xFF, 0xFF, 0xFE, 0x04, 0x03, 0x03, 0x01, 0xF6}));
}

TEST(Protocol1, SyncWriteOfFourServos) {
  // Goal position and speed (4 bytes at 30) of IDs 0 to 3: 0x010 / 0x150, 0x220 / 0x360,
  // 0x030 / 0x170, 0x220 / 0x380.
  const Bytes got = sync_write(Protocol::k1, 0x1E, 4,
                               {{0, {0x10, 0x00, 0x50, 0x01}}, {1, {0x20, 0x02, 0x60, 0x03}}, {2, {0x30, 0x00, 0x70, 0x01}},
                                {3, {0x20, 0x02, 0x80, 0x03}}});
  EXPECT_EQ(got, (Bytes{0xFF, 0xFF, 0xFE, 0x18, 0x83, 0x1E, 0x04, 0x00, 0x10, 0x00, 0x50, 0x01, 0x01, 0x20, 0x02, 0x60,
                        0x03, 0x02, 0x30, 0x00, 0x70, 0x01, 0x03, 0x20, 0x02, 0x80, 0x03, 0x12}));
  EXPECT_THROW(read(Protocol::k1, 1, 300, 1), std::invalid_argument);  // one-byte addresses
}

TEST(Protocol1, ErrorBitsAreNamed) {
  EXPECT_EQ(error_bits_v1(0x20 | 0x04), "overheating, overload");
  EXPECT_EQ(error_bits_v1(0), "");
  EXPECT_STREQ(error_name_v2(0x80 | 3), "CRC error");
}

// --- Streams: garbage, corruption, truncation ------------------------------------------------

Bytes random_status(Protocol p, std::mt19937& gen, Packet* out) {
  Packet pk;
  pk.id = static_cast<std::uint8_t>(gen() % 253);
  pk.instruction = p == Protocol::k2 ? inst::kStatus : 0;
  pk.error = 0;
  const int n = static_cast<int>(gen() % 6);
  for (int i = 0; i < n; ++i) {
    // Positions and small values, as a servo sends (Protocol 2.0 with FF FF FD sometimes).
    pk.params.push_back(p == Protocol::k2 ? std::array<std::uint8_t, 5>{0xFF, 0xFD, 0x00, 0x12, 0xA6}[gen() % 5]
                                          : static_cast<std::uint8_t>(gen() % 16));
  }
  if (p == Protocol::k1) pk.instruction = pk.error;
  *out = pk;
  return encode_status(p, pk.id, pk.error, pk.params);
}

class Streams : public ::testing::TestWithParam<Protocol> {};

TEST_P(Streams, RandomBytesNeverCrashAndStayBounded) {
  std::mt19937 gen(11);
  Parser parser(GetParam(), 64);
  for (int i = 0; i < 200000; ++i) {
    // Bytes biased toward header bytes, so that many frames start and fail.
    const std::uint8_t b = (gen() % 3 == 0) ? 0xFF : (gen() % 4 == 0) ? 0xFD : static_cast<std::uint8_t>(gen());
    parser.feed(&b, 1);
    while (parser.next()) {
    }
    ASSERT_LT(parser.buffered(), 64u + 16u);
  }
  EXPECT_GT(parser.counters().crc_errors + parser.counters().malformed, 0u);
}

TEST_P(Streams, GoodPacketsAmongGarbageAreAllFound) {
  std::mt19937 gen(12);
  const Protocol p = GetParam();
  Bytes stream;
  std::vector<Packet> sent;
  for (int i = 0; i < 300; ++i) {
    const int junk = static_cast<int>(gen() % 5);
    // Garbage that cannot contain a header (no FF): a resync must not cost the next packet.
    for (int j = 0; j < junk; ++j) stream.push_back(static_cast<std::uint8_t>(gen() % 0xF0));
    Packet pk;
    const Bytes b = random_status(p, gen, &pk);
    stream.insert(stream.end(), b.begin(), b.end());
    sent.push_back(pk);
  }
  for (std::size_t chunk : {1, 5, 64, 100000}) {
    const auto got = parse_all(p, stream, chunk);
    ASSERT_EQ(got.size(), sent.size()) << "chunk " << chunk;
    for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(got[i], sent[i]) << i;
  }
}

TEST(Protocol2Stream, NoCorruptedPacketIsEverAccepted) {
  // A flipped bit, a dropped byte or an inserted byte in one packet of a stream (a SyncRead's
  // replies come back to back): what comes out is only ever packets that were sent, never a
  // changed one. The CRC-16 catches every burst of up to 16 bits.
  std::mt19937 gen(13);
  const Protocol p = Protocol::k2;
  int trials = 0, lost = 0;
  for (int t = 0; t < 400; ++t) {
    std::vector<Packet> sent(3);
    Bytes parts[3];
    for (int k = 0; k < 3; ++k) parts[k] = random_status(p, gen, &sent[k]);
    Bytes victim = parts[1];
    for (int mode = 0; mode < 3; ++mode) {
      Bytes bad = victim;
      const std::size_t at = gen() % bad.size();
      if (mode == 0) bad[at] ^= static_cast<std::uint8_t>(1u << (gen() % 8));
      if (mode == 1) bad.erase(bad.begin() + static_cast<std::ptrdiff_t>(at));
      if (mode == 2) bad.insert(bad.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(gen()));
      Bytes stream = parts[0];
      stream.insert(stream.end(), bad.begin(), bad.end());
      stream.insert(stream.end(), parts[2].begin(), parts[2].end());
      ++trials;
      for (const Packet& got : parse_all(p, stream, 1 + gen() % 8)) {
        const bool known = got == sent[0] || got == sent[2] || (bad == victim && got == sent[1]);
        // An inserted byte can leave the packet intact (before the header): that is the same packet.
        const bool same_as_victim = got == sent[1] && mode == 2;
        EXPECT_TRUE(known || same_as_victim) << "trial " << t << " mode " << mode << ": a corrupted packet was accepted";
      }
      lost += parse_all(p, stream).size() < 3;
    }
  }
  EXPECT_GT(lost, trials / 2);  // the corrupted packets were mostly dropped (not just the stream)
}

TEST(Protocol1Reply, NoSingleBitErrorPassesTheChecks) {
  // Protocol 1.0 has an 8-bit checksum and no SyncRead: each instruction gets one reply. Every
  // single-bit error in a lone reply is either dropped or changes the parameter count, which
  // the bus checks against the length it asked for.
  std::mt19937 gen(14);
  int checked = 0;
  for (int t = 0; t < 200; ++t) {
    Packet pk;
    const Bytes good = random_status(Protocol::k1, gen, &pk);
    for (std::size_t byte = 0; byte < good.size(); ++byte)
      for (int bit = 0; bit < 8; ++bit) {
        Bytes bad = good;
        bad[byte] ^= static_cast<std::uint8_t>(1u << bit);
        for (const Packet& got : parse_all(Protocol::k1, bad)) {
          const bool passes = got.id == pk.id && got.params.size() == pk.params.size();
          EXPECT_FALSE(passes && !(got == pk)) << "byte " << byte << " bit " << bit;
        }
        ++checked;
      }
  }
  EXPECT_GT(checked, 5000);
}

TEST_P(Streams, AnImpossibleLengthDoesNotStallTheParser) {
  const Protocol p = GetParam();
  Bytes stream = p == Protocol::k2 ? Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF} : Bytes{0xFF, 0xFF, 0x01, 0x00};
  Packet pk;
  std::mt19937 gen(3);
  const Bytes good = random_status(p, gen, &pk);
  stream.insert(stream.end(), good.begin(), good.end());
  const auto got = parse_all(p, stream);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], pk);
}

INSTANTIATE_TEST_SUITE_P(BothProtocols, Streams, ::testing::Values(Protocol::k1, Protocol::k2),
                         [](const auto& info) { return info.param == Protocol::k1 ? "v1" : "v2"; });

}  // namespace
}  // namespace ijpf::dynamixel
