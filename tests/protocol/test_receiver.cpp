// The receiver under a hostile line: garbage, bit flips, truncation, overflow, malformed frames.
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>

#include "tests/protocol/examples.hpp"
#include "tests/protocol/helpers.hpp"

namespace proto = gaitlab::proto;
using proto::test::Bytes;
using proto::test::feed;
using proto::test::same_frame;

namespace {

// The frame a correct receiver must deliver for `bytes` (a clean wire frame).
proto::Frame decoded(const Bytes& bytes) {
  proto::FrameReceiver rx;
  const auto frames = feed(rx, bytes);
  REQUIRE(frames.size() == 1);
  return frames[0];
}

Bytes cat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

const Bytes& probe_bytes() {
  static const Bytes probe =
      proto::test::wire(proto::SensorSample{7, 8, {-1, 0, 1}, 256, 9, 0, 2, {-5, 5}}, 42);
  return probe;
}

// After whatever came before, a clean frame must arrive intact.
void require_probe_received(proto::FrameReceiver& rx) {
  const auto frames = feed(rx, probe_bytes());
  REQUIRE(frames.size() == 1);
  CHECK(same_frame(frames[0], decoded(probe_bytes())));
}

Bytes max_size_frame() {
  uint8_t payload[proto::kMaxPayload];
  for (size_t i = 0; i < sizeof payload; ++i) payload[i] = static_cast<uint8_t>(i * 37 + 1);
  Bytes out(proto::kMaxWireFrame);
  out.resize(proto::encode_frame_raw(proto::MsgType::Heartbeat, 1, 0, payload, sizeof payload,
                                     out.data(), out.size()));
  return out;
}

}  // namespace

TEST_CASE("random garbage is never accepted and the next frame is received") {
  for (uint32_t seed : {1u, 2u, 3u, 4u}) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> byte(0, 255);
    // Zero bytes are made common so the garbage is cut into many short candidate frames.
    std::uniform_int_distribution<int> zero(0, seed * 8);
    Bytes garbage(40000);
    for (auto& b : garbage) b = zero(rng) == 0 ? 0 : static_cast<uint8_t>(byte(rng));
    INFO("seed " << seed);
    proto::FrameReceiver rx;
    CHECK(feed(rx, garbage).empty());
    CHECK(rx.counters().frames_ok == 0);
    CHECK(rx.counters().bad_frames() > 0);
    // Garbage may end mid-frame: the first frame after it may merge with the tail and be lost, the
    // one after must arrive.
    const auto frames = feed(rx, cat(probe_bytes(), probe_bytes()));
    REQUIRE(!frames.empty());
    CHECK(frames.size() <= 2);
    for (const auto& f : frames) CHECK(same_frame(f, decoded(probe_bytes())));
    if (garbage.back() == proto::kDelimiter) CHECK(frames.size() == 2);
  }
}

TEST_CASE("garbage that ends with a delimiter costs no following frame") {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes garbage(20000);
  for (auto& b : garbage) b = static_cast<uint8_t>(byte(rng));
  garbage.push_back(proto::kDelimiter);
  proto::FrameReceiver rx;
  CHECK(feed(rx, garbage).empty());
  require_probe_received(rx);
}

TEST_CASE("every single bit flip is rejected or never accepted as a different message") {
  for (const auto& ex : proto::examples::all()) {
    const Bytes clean = ex.encode();
    const proto::Frame want = decoded(clean);
    INFO("example " << ex.name);
    for (size_t bit = 0; bit < clean.size() * 8; ++bit) {
      Bytes flipped = clean;
      flipped[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
      INFO("bit " << bit);
      proto::FrameReceiver rx;
      const auto frames = feed(rx, flipped);
      for (const auto& f : frames) REQUIRE(same_frame(f, want));
      if (frames.empty() && bit / 8 + 1 < clean.size()) CHECK(rx.counters().bad_frames() >= 1);
      if (bit / 8 + 1 == clean.size()) {
        // The delimiter itself was hit: the frame runs into the next one, which is lost with it.
        CHECK(feed(rx, probe_bytes()).empty());
      }
      require_probe_received(rx);
    }
  }
}

TEST_CASE("every truncated frame followed by a delimiter is rejected") {
  for (const auto& ex : proto::examples::all()) {
    const Bytes clean = ex.encode();
    INFO("example " << ex.name);
    for (size_t keep = 1; keep + 1 < clean.size(); ++keep) {
      Bytes cut(clean.begin(), clean.begin() + static_cast<std::ptrdiff_t>(keep));
      cut.push_back(proto::kDelimiter);
      INFO("prefix of " << keep << " bytes");
      proto::FrameReceiver rx;
      CHECK(feed(rx, cut).empty());
      CHECK(rx.counters().bad_frames() == 1);
      require_probe_received(rx);
    }
  }
}

TEST_CASE("a maximum size frame is received and one byte more is an overflow") {
  const Bytes max = max_size_frame();
  REQUIRE(max.size() == proto::kMaxWireFrame);
  proto::FrameReceiver rx;
  const auto frames = feed(rx, max);
  REQUIRE(frames.size() == 1);
  CHECK(frames[0].header.len == proto::kMaxPayload);

  Bytes longer(max.begin(), max.end() - 1);
  longer.push_back(0x55);
  longer.push_back(proto::kDelimiter);
  CHECK(feed(rx, longer).empty());
  CHECK(rx.counters().overflows == 1);
  require_probe_received(rx);
}

TEST_CASE("an oversize frame is counted as overflow and never delivered truncated") {
  for (size_t extra : {1u, 2u, 50u, 1000u}) {
    INFO(extra << " bytes too many");
    proto::FrameReceiver rx;
    // A valid frame whose delimiter is lost, run on by non-zero bytes: a receiver that keeps the
    // first bytes and delivers them would hand over the valid frame inside the overflow.
    Bytes run(probe_bytes().begin(), probe_bytes().end() - 1);
    while (run.size() < proto::kMaxWireFrame - 1 + extra) run.push_back(0x7E);
    run.push_back(proto::kDelimiter);
    CHECK(feed(rx, run).empty());
    CHECK(rx.counters().overflows == 1);
    CHECK(rx.counters().bad_frames() == 1);
    require_probe_received(rx);
    CHECK(rx.counters().frames_ok == 1);
  }
}

TEST_CASE("back-to-back frames with no idle bytes are all received in order") {
  const auto examples = proto::examples::all();
  Bytes stream;
  std::vector<proto::Frame> want;
  for (int round = 0; round < 50; ++round) {
    for (const auto& ex : examples) {
      const Bytes b = ex.encode();
      want.push_back(decoded(b));
      stream = cat(stream, b);
    }
  }
  proto::FrameReceiver rx;
  const auto frames = feed(rx, stream);
  REQUIRE(frames.size() == want.size());
  for (size_t i = 0; i < want.size(); ++i) CHECK(same_frame(frames[i], want[i]));
  CHECK(rx.counters().bad_frames() == 0);
  CHECK(rx.counters().frames_ok == want.size());
}

TEST_CASE("idle delimiters between frames are not errors") {
  proto::FrameReceiver rx;
  CHECK(feed(rx, Bytes(10, proto::kDelimiter)).empty());
  CHECK(rx.counters().bad_frames() == 0);
  require_probe_received(rx);
}

TEST_CASE("a length field that disagrees with the frame is counted as a length error") {
  const uint8_t hb = static_cast<uint8_t>(proto::MsgType::Heartbeat);
  const uint8_t seed = proto::crc_seed(proto::MsgType::Heartbeat);
  const Bytes payload{1, 0, 3, 0, 0, 0, 0x40, 0xE2, 0x01, 0x00};
  for (uint8_t len : {uint8_t{9}, uint8_t{11}, uint8_t{0}, uint8_t{97}, uint8_t{255}}) {
    INFO("len " << int(len));
    proto::FrameReceiver rx;
    CHECK(feed(rx, proto::test::stuff(proto::test::raw_frame(1, hb, 0, len, payload, seed))).empty());
    CHECK(rx.counters().length_errors == 1);
    CHECK(rx.counters().bad_frames() == 1);
    require_probe_received(rx);
  }
  // Shorter than a header and a CRC.
  proto::FrameReceiver rx;
  CHECK(feed(rx, proto::test::stuff({1, hb, 0, 0, 0, 0})).empty());
  CHECK(rx.counters().length_errors == 1);
}

TEST_CASE("a frame of an unknown type is counted as unknown") {
  for (uint8_t type : {uint8_t{0}, proto::kMsgTypeCount, uint8_t{0xFF}}) {
    INFO("type " << int(type));
    proto::FrameReceiver rx;
    const Bytes f = proto::test::raw_frame(1, type, 0, 1, {5}, proto::crc_seed(proto::MsgType(type)));
    CHECK(feed(rx, proto::test::stuff(f)).empty());
    CHECK(rx.counters().unknown_types == 1);
    CHECK(rx.counters().bad_frames() == 1);
    require_probe_received(rx);
  }
}

TEST_CASE("invalid stuffing and a bad crc land in their own counters") {
  proto::FrameReceiver rx;
  CHECK(feed(rx, {0x09, 0x01, 0x02, proto::kDelimiter}).empty());
  CHECK(rx.counters().cobs_errors == 1);
  Bytes f = proto::test::raw_frame(1, 8, 0, 1, {5}, proto::crc_seed(proto::MsgType::Estop));
  f[5] ^= 0x40;  // the payload changed after the CRC was computed
  CHECK(feed(rx, proto::test::stuff(f)).empty());
  CHECK(rx.counters().crc_errors == 1);
  CHECK(rx.counters().bad_frames() == 2);
  require_probe_received(rx);
}

TEST_CASE("a frame seeded with another type's crc seed is rejected") {
  const Bytes payload{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13};
  for (uint8_t t = 1; t < proto::kMsgTypeCount; ++t) {
    for (uint8_t other = 1; other < proto::kMsgTypeCount; ++other) {
      if (other == t) continue;
      INFO("type " << int(t) << " seeded as " << int(other));
      proto::FrameReceiver rx;
      const Bytes f =
          proto::test::raw_frame(1, t, 0, 13, payload, proto::crc_seed(proto::MsgType(other)));
      CHECK(feed(rx, proto::test::stuff(f)).empty());
      CHECK(rx.counters().crc_errors == 1);
    }
  }
}

TEST_CASE("a peer with a different definition of a message is rejected by the crc seed") {
  // The same HELLO fields, but a peer whose schema says the nonce is a u16.
  const uint32_t h = proto::fnv1a("HELLO u8:protocol_version u32:schema_hash u16:nonce");
  const uint8_t foreign_seed = static_cast<uint8_t>(h ^ (h >> 8) ^ (h >> 16) ^ (h >> 24));
  REQUIRE(foreign_seed != proto::crc_seed(proto::MsgType::Hello));
  const Bytes payload{1, 0x04, 0x8B, 0xC7, 0x28, 1, 2, 3, 4};
  proto::FrameReceiver rx;
  CHECK(feed(rx, proto::test::stuff(proto::test::raw_frame(1, 1, 0, 9, payload, foreign_seed)))
            .empty());
  CHECK(rx.counters().crc_errors == 1);
  const auto ok = feed(rx, proto::test::stuff(proto::test::raw_frame(
                               1, 1, 0, 9, payload, proto::crc_seed(proto::MsgType::Hello))));
  CHECK(ok.size() == 1);
}

TEST_CASE("a frame of another protocol version is delivered with its version") {
  // A version-3 host whose HELLO keeps this version's 18-byte layout.
  constexpr uint8_t kForeign = proto::kProtocolVersion + 1;
  Bytes payload{kForeign, 0xEF, 0xBE, 0xAD, 0xDE, 1, 2, 3, 4, proto::kHelloTakeOver};
  payload.resize(10 + proto::kHelloAuthSize, 0x5A);
  proto::FrameReceiver rx;
  const auto frames = feed(rx, proto::test::stuff(proto::test::raw_frame(
                                   kForeign, 1, 0, static_cast<uint8_t>(payload.size()), payload,
                                   proto::crc_seed(proto::MsgType::Hello))));
  REQUIRE(frames.size() == 1);
  CHECK(frames[0].header.version == kForeign);
  proto::Hello hello{};
  REQUIRE(proto::decode_frame(frames[0], hello));
  CHECK(hello.protocol_version == kForeign);
  CHECK(hello.schema_hash == 0xDEADBEEFu);
  CHECK(hello.flags == proto::kHelloTakeOver);
  CHECK(hello.auth[7] == 0x5A);
}

TEST_CASE("a valid frame whose payload does not fit its message is delivered but not decoded") {
  // One byte short of a HEARTBEAT, and one too many: framing is fine, the message is not.
  for (uint8_t len : {uint8_t{9}, uint8_t{11}}) {
    const Bytes payload(len, 0x01);
    proto::FrameReceiver rx;
    const auto frames = feed(rx, proto::test::stuff(proto::test::raw_frame(
                                     1, 3, 0, len, payload, proto::crc_seed(proto::MsgType::Heartbeat))));
    REQUIRE(frames.size() == 1);
    proto::Heartbeat hb{};
    CHECK_FALSE(proto::decode_frame(frames[0], hb));
  }
  // A joint count above kMaxJoints and an unknown enum value are refused by the decoder too.
  proto::FrameReceiver rx;
  Bytes jc{0, 0, 0, 9};
  for (int i = 0; i < 9; ++i) jc.insert(jc.end(), {1, 0});
  auto frames = feed(rx, proto::test::stuff(proto::test::raw_frame(
                             1, 4, 0, static_cast<uint8_t>(jc.size()), jc,
                             proto::crc_seed(proto::MsgType::JointCommand))));
  REQUIRE(frames.size() == 1);
  proto::JointCommand cmd{};
  CHECK_FALSE(proto::decode_frame(frames[0], cmd));
  frames = feed(rx, proto::test::stuff(proto::test::raw_frame(
                        1, 4, 0, 4, {3, 0, 0, 0}, proto::crc_seed(proto::MsgType::JointCommand))));
  REQUIRE(frames.size() == 1);
  CHECK_FALSE(proto::decode_frame(frames[0], cmd));  // mode 3 does not exist
}

TEST_CASE("receiver counters saturate instead of wrapping") {
  proto::FrameReceiver rx;
  const Bytes bad{0x09, 0x01, proto::kDelimiter};
  size_t delivered = 0;
  for (int i = 0; i < 70000; ++i) {
    for (uint8_t b : bad) delivered += rx.push(b) ? 1 : 0;
  }
  CHECK(delivered == 0);
  CHECK(rx.counters().cobs_errors == 0xFFFF);
  CHECK(rx.counters().bad_frames() == 0xFFFF);
  require_probe_received(rx);
}
