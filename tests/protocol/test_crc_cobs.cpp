// The CRC against its published check value and Boost.CRC, and COBS at its edges.
#include <catch2/catch.hpp>

#include <algorithm>
#include <boost/crc.hpp>
#include <cstdint>
#include <random>
#include <set>

#include "tests/protocol/helpers.hpp"

namespace proto = gaitlab::proto;
using proto::test::Bytes;

namespace {

using BoostMcrf4xx = boost::crc_optimal<16, 0x1021, 0xFFFF, 0, true, true>;

uint16_t boost_crc(const Bytes& data) {
  BoostMcrf4xx crc;
  crc.process_bytes(data.data(), data.size());
  return static_cast<uint16_t>(crc.checksum());
}

Bytes random_bytes(std::mt19937& rng, size_t len, int zero_one_in) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> zero(0, zero_one_in - 1);
  Bytes b(len);
  for (auto& v : b) v = zero(rng) == 0 ? 0 : static_cast<uint8_t>(byte(rng));
  return b;
}

Bytes encode(const Bytes& in) {
  Bytes out(proto::cobs_max_encoded(in.size()));
  const size_t n = proto::cobs_encode(in.data(), in.size(), out.data(), out.size());
  REQUIRE(n > 0);
  out.resize(n);
  return out;
}

// Decodes into a buffer with room to spare; returns the decoded bytes, or nothing on -1.
bool decode(const Bytes& in, Bytes& out) {
  out.assign(in.size() + 8, 0xAA);
  const int n = proto::cobs_decode(in.data(), in.size(), out.data(), out.size());
  if (n < 0) return false;
  out.resize(static_cast<size_t>(n));
  return true;
}

void check_round_trip(const Bytes& in) {
  const Bytes enc = encode(in);
  CHECK(enc.size() <= proto::cobs_max_encoded(in.size()));
  for (uint8_t b : enc) REQUIRE(b != 0);
  Bytes dec;
  REQUIRE(decode(enc, dec));
  CHECK(dec == in);
}

}  // namespace

TEST_CASE("crc16 gives the mcrf4xx check value over 123456789") {
  const Bytes check{'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(proto::crc16(check.data(), check.size()) == 0x6F91);
  static_assert(proto::crc16_update(proto::kCrcInit, 0) != proto::kCrcInit);
  CHECK(boost_crc(check) == 0x6F91);
}

TEST_CASE("crc16 agrees with boost crc_optimal on random data") {
  std::mt19937 rng(20261213);
  std::uniform_int_distribution<size_t> len(0, 300);
  for (int i = 0; i < 2000; ++i) {
    const Bytes data = random_bytes(rng, len(rng), 8);
    INFO("buffer " << i << " of " << data.size() << " bytes");
    REQUIRE(proto::crc16(data.data(), data.size()) == boost_crc(data));
  }
}

TEST_CASE("frame crc is the plain crc over the seed byte then header and payload") {
  std::mt19937 rng(7);
  for (uint8_t t = 1; t < proto::kMsgTypeCount; ++t) {
    const auto type = static_cast<proto::MsgType>(t);
    const Bytes body = random_bytes(rng, 5 + t, 4);
    Bytes seeded(body.size() + 1, proto::crc_seed(type));
    std::copy(body.begin(), body.end(), seeded.begin() + 1);
    CHECK(proto::frame_crc(body.data(), body.size(), type) == boost_crc(seeded));
  }
}

// The board looks seeds up in kCrcSeeds; the table must be what crc_seed() says, computed by the
// compiler (a static_assert fails to compile if it were not a constant expression).
static_assert(proto::kCrcSeeds.seed[static_cast<uint8_t>(proto::MsgType::SensorSample)] ==
                  proto::crc_seed(proto::MsgType::SensorSample),
              "kCrcSeeds is evaluated at compile time");

TEST_CASE("the compile-time crc seed table equals crc_seed for every type id") {
  for (uint8_t t = 0; t < proto::kMsgTypeCount; ++t) {
    INFO("type " << int(t));
    CHECK(proto::kCrcSeeds.seed[t] == proto::crc_seed(static_cast<proto::MsgType>(t)));
  }
  // Past the table frame_crc seeds with crc_seed()'s 0, as for type 0.
  const Bytes body{2, 200, 0, 0, 0};
  const auto beyond = static_cast<proto::MsgType>(proto::kMsgTypeCount);
  CHECK(proto::crc_seed(beyond) == 0);
  CHECK(proto::frame_crc(body.data(), body.size(), beyond) ==
        proto::frame_crc(body.data(), body.size(), static_cast<proto::MsgType>(0)));
}

TEST_CASE("every message type has its own crc seed") {
  std::set<uint8_t> seeds;
  for (uint8_t t = 1; t < proto::kMsgTypeCount; ++t) {
    seeds.insert(proto::crc_seed(static_cast<proto::MsgType>(t)));
  }
  CHECK(seeds.size() == proto::kMsgTypeCount - 1u);
}

TEST_CASE("cobs encodes an empty input as a single code byte") {
  const Bytes enc = encode({});
  CHECK(enc == Bytes{0x01});
  Bytes dec{1, 2, 3};
  REQUIRE(decode(enc, dec));
  CHECK(dec.empty());
}

TEST_CASE("cobs encodes all zeros as one code byte per zero plus one") {
  for (size_t n : {1u, 2u, 100u, 254u, 255u, 600u}) {
    INFO(n << " zeros");
    const Bytes zeros(n, 0);
    const Bytes enc = encode(zeros);
    CHECK(enc == Bytes(n + 1, 0x01));
    check_round_trip(zeros);
  }
}

TEST_CASE("cobs round-trips runs of 253 254 and 255 non-zero bytes") {
  for (size_t n : {252u, 253u, 254u, 255u, 508u, 509u}) {
    Bytes run(n);
    for (size_t i = 0; i < n; ++i) run[i] = static_cast<uint8_t>(1 + i % 255);
    INFO("run of " << n);
    check_round_trip(run);
    const Bytes enc = encode(run);
    // A block of 254 data bytes is the only one without an implied zero.
    CHECK(enc[0] == (n >= 254 ? 0xFF : n + 1));
    // The same runs followed or preceded by a zero.
    Bytes tail = run;
    tail.push_back(0);
    check_round_trip(tail);
    Bytes head(n + 1, 0);
    std::copy(run.begin(), run.end(), head.begin() + 1);
    check_round_trip(head);
  }
}

TEST_CASE("cobs round-trips random data with and without zeros") {
  std::mt19937 rng(99);
  std::uniform_int_distribution<size_t> len(0, 700);
  for (int zero_one_in : {1, 2, 16, 256, 1 << 20}) {
    for (int i = 0; i < 200; ++i) check_round_trip(random_bytes(rng, len(rng), zero_one_in));
  }
}

TEST_CASE("cobs rejects invalid stuffing") {
  Bytes dec;
  CHECK_FALSE(decode({0x00}, dec));                    // a zero code byte
  CHECK_FALSE(decode({0x03, 0x11, 0x00}, dec));        // a zero inside a block
  CHECK_FALSE(decode({0x05, 0x11, 0x22}, dec));        // a code that runs past the end
  CHECK_FALSE(decode({0x02, 0x11, 0x04, 0x01}, dec));  // the second code runs past the end
  CHECK_FALSE(decode({0xFF, 0x01}, dec));
  CHECK(decode({0x02, 0x11, 0x01}, dec));  // control: the valid neighbour of the cases above
  CHECK(dec == Bytes{0x11, 0x00});
}

TEST_CASE("cobs refuses to encode or decode past the caller's capacity") {
  const Bytes in{1, 2, 0, 3};
  uint8_t out[8];
  CHECK(proto::cobs_encode(in.data(), in.size(), out, proto::cobs_max_encoded(in.size()) - 1) == 0);
  const Bytes enc = encode(in);
  CHECK(proto::cobs_decode(enc.data(), enc.size(), out, in.size() - 1) == -1);
  CHECK(proto::cobs_decode(enc.data(), enc.size(), out, in.size()) == static_cast<int>(in.size()));
}
