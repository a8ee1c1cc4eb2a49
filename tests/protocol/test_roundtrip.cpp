// Every message survives encode_frame -> FrameReceiver -> decode_frame with awkward values.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>

#include "tests/protocol/helpers.hpp"

namespace proto = gaitlab::proto;
using proto::test::Bytes;

namespace {

// Sends `msg` through a fresh receiver one byte at a time; the frame must complete exactly at the
// delimiter and decode back as T.
template <typename T>
T round_trip(const T& msg, uint8_t seq) {
  const Bytes bytes = proto::test::wire(msg, seq);
  REQUIRE(!bytes.empty());
  REQUIRE(bytes.size() <= proto::kMaxWireFrame);
  for (size_t i = 0; i + 1 < bytes.size(); ++i) REQUIRE(bytes[i] != proto::kDelimiter);
  proto::FrameReceiver rx;
  for (size_t i = 0; i + 1 < bytes.size(); ++i) REQUIRE_FALSE(rx.push(bytes[i]));
  REQUIRE(rx.push(bytes.back()));
  const proto::Frame& f = rx.frame();
  CHECK(f.header.version == proto::kProtocolVersion);
  CHECK(f.header.type == proto::MessageType<T>::value);
  CHECK(f.header.seq == seq);
  CHECK(f.header.flags == 0);
  T out{};
  REQUIRE(proto::decode_frame(f, out));
  CHECK(rx.counters().frames_ok == 1);
  CHECK(rx.counters().bad_frames() == 0);
  return out;
}

constexpr int16_t kI16Min = std::numeric_limits<int16_t>::min();
constexpr int16_t kI16Max = std::numeric_limits<int16_t>::max();

}  // namespace

TEST_CASE("hello round-trips with zero bytes in its hash and nonce") {
  const proto::Hello in{proto::kProtocolVersion, 0x00FF0000u, 0x00000001u, 0, {}};
  const auto out = round_trip(in, 0);
  CHECK(out.protocol_version == in.protocol_version);
  CHECK(out.schema_hash == in.schema_hash);
  CHECK(out.nonce == in.nonce);
  const auto out2 = round_trip(proto::Hello{0xFF, 0xFFFFFFFFu, 0, 0, {}}, 255);
  CHECK(out2.protocol_version == 0xFF);
  CHECK(out2.schema_hash == 0xFFFFFFFFu);
  CHECK(out2.nonce == 0u);
}

TEST_CASE("capabilities round-trip with the maximum joint count and extreme limits") {
  proto::Capabilities in{};
  in.protocol_version = proto::kProtocolVersion;
  in.schema_hash = proto::kSchemaHash;
  in.robot = proto::RobotKind::Brat;
  in.fw_major = 0;
  in.fw_minor = 255;
  in.fw_patch = 7;
  in.reset_cause = 0x08;
  in.sensor = proto::SensorKind::Mpu6050;
  in.accel_lsb_per_g = 16384;
  in.heartbeat_timeout_ms = 5000;
  in.nonce_echo = 0xA5000000u;
  in.joint_count = proto::kMaxJoints;
  for (uint8_t i = 0; i < proto::kMaxJoints; ++i) {
    in.joints[i].kind = (i % 2) ? proto::JointKind::ServoMicros : proto::JointKind::StepperSteps;
    in.joints[i].min = static_cast<int16_t>(kI16Min + i);
    in.joints[i].max = static_cast<int16_t>(i == 3 ? 0 : kI16Max - i);
  }
  const auto out = round_trip(in, 17);
  CHECK(out.protocol_version == in.protocol_version);
  CHECK(out.schema_hash == in.schema_hash);
  CHECK(out.robot == in.robot);
  CHECK(out.fw_major == in.fw_major);
  CHECK(out.fw_minor == in.fw_minor);
  CHECK(out.fw_patch == in.fw_patch);
  CHECK(out.reset_cause == in.reset_cause);
  CHECK(out.sensor == in.sensor);
  CHECK(out.accel_lsb_per_g == in.accel_lsb_per_g);
  CHECK(out.heartbeat_timeout_ms == in.heartbeat_timeout_ms);
  CHECK(out.nonce_echo == in.nonce_echo);
  REQUIRE(out.joint_count == in.joint_count);
  for (uint8_t i = 0; i < in.joint_count; ++i) {
    CHECK(out.joints[i].kind == in.joints[i].kind);
    CHECK(out.joints[i].min == in.joints[i].min);
    CHECK(out.joints[i].max == in.joints[i].max);
  }
}

TEST_CASE("capabilities with no joints round-trip") {
  proto::Capabilities in{};
  in.robot = proto::RobotKind::Unknown;
  in.sensor = proto::SensorKind::None;
  in.joint_count = 0;
  const auto out = round_trip(in, 1);
  CHECK(out.joint_count == 0);
  CHECK(out.robot == proto::RobotKind::Unknown);
  CHECK(out.sensor == proto::SensorKind::None);
}

TEST_CASE("heartbeat round-trips with saturated counters") {
  const proto::Heartbeat in{proto::NodeState::Faulted, proto::FaultCode::Estop, 0xFFFF, 0x0100,
                            0xFFFFFFFFu, 0};
  const auto out = round_trip(in, 200);
  CHECK(out.state == in.state);
  CHECK(out.last_fault == in.last_fault);
  CHECK(out.bad_frames == in.bad_frames);
  CHECK(out.rx_overruns == in.rx_overruns);
  CHECK(out.uptime_ms == in.uptime_ms);
}

TEST_CASE("joint command round-trips negative targets and the maximum count") {
  proto::JointCommand in{proto::CommandMode::AbsoluteSteps, 0xFFFF, proto::kMaxJoints,
                         {kI16Min, kI16Max, 0, -1, 256, -256, 1, -2048}};
  const auto out = round_trip(in, 3);
  CHECK(out.mode == in.mode);
  CHECK(out.duration_ms == in.duration_ms);
  REQUIRE(out.count == in.count);
  for (uint8_t i = 0; i < in.count; ++i) CHECK(out.targets[i] == in.targets[i]);
}

TEST_CASE("joint command with zero joints round-trips") {
  const proto::JointCommand in{proto::CommandMode::RelativeSteps, 0, 0, {}};
  const auto out = round_trip(in, 0);
  CHECK(out.mode == in.mode);
  CHECK(out.count == 0);
}

TEST_CASE("sensor sample round-trips negative accelerations and every flag") {
  proto::SensorSample in{0xFFFFFFFFu, 0x00000100u, {kI16Min, 0, kI16Max}, 256, 0xFE,
                         proto::kSampleClamped | proto::kSampleEstopped | proto::kSampleSensorFault |
                             proto::kSampleMoved,
                         proto::kMaxJoints, {-1, -2, -3, 0, 4096, -4096, kI16Max, kI16Min}};
  const auto out = round_trip(in, 9);
  CHECK(out.sample_counter == in.sample_counter);
  CHECK(out.device_time_us == in.device_time_us);
  for (int i = 0; i < 3; ++i) CHECK(out.accel_raw[i] == in.accel_raw[i]);
  CHECK(out.accel_lsb_per_g == in.accel_lsb_per_g);
  CHECK(out.command_seq == in.command_seq);
  CHECK(out.flags == in.flags);
  REQUIRE(out.joint_count == in.joint_count);
  for (uint8_t i = 0; i < in.joint_count; ++i) CHECK(out.positions[i] == in.positions[i]);
}

TEST_CASE("ack round-trips") {
  const proto::Ack in{0, proto::MsgType::ConfigValue, proto::Status::Faulted};
  const auto out = round_trip(in, 4);
  CHECK(out.ref_seq == in.ref_seq);
  CHECK(out.ref_type == in.ref_type);
  CHECK(out.status == in.status);
}

TEST_CASE("nack round-trips both versions and schemas and keeps an unknown ref type") {
  const proto::Nack in{255, static_cast<proto::MsgType>(0xEE), proto::Status::VersionMismatch, 1, 2,
                       0x00000000u, 0x80000001u, 0, 0};
  const auto out = round_trip(in, 5);
  CHECK(out.ref_seq == in.ref_seq);
  CHECK(static_cast<uint8_t>(out.ref_type) == 0xEE);
  CHECK(out.status == in.status);
  CHECK(out.board_version == in.board_version);
  CHECK(out.host_version == in.host_version);
  CHECK(out.board_schema == in.board_schema);
  CHECK(out.host_schema == in.host_schema);
}

TEST_CASE("estop round-trips a zero reason") {
  CHECK(round_trip(proto::Estop{0}, 6).reason == 0);
  CHECK(round_trip(proto::Estop{0xFF}, 7).reason == 0xFF);
}

TEST_CASE("clear estop round-trips with an empty payload") {
  const Bytes bytes = proto::test::wire(proto::ClearEstop{}, 8);
  CHECK(bytes.size() == proto::kHeaderSize + proto::kCrcSize + 2);
  (void)round_trip(proto::ClearEstop{}, 8);
}

TEST_CASE("fault round-trips") {
  const proto::Fault in{proto::FaultCode::RxOverrun, 0xFF00};
  const auto out = round_trip(in, 10);
  CHECK(out.code == in.code);
  CHECK(out.detail == in.detail);
}

TEST_CASE("config set round-trips the most negative value") {
  const proto::ConfigSet in{proto::ConfigKey::TiltLimitDeg, std::numeric_limits<int32_t>::min()};
  const auto out = round_trip(in, 11);
  CHECK(out.key == in.key);
  CHECK(out.value == in.value);
}

TEST_CASE("config get round-trips and keeps an unknown key for the node to refuse") {
  const auto out = round_trip(proto::ConfigGet{static_cast<proto::ConfigKey>(0x7F)}, 12);
  CHECK(static_cast<uint8_t>(out.key) == 0x7F);
  CHECK_FALSE(proto::is_known_config_key(out.key));
  CHECK(round_trip(proto::ConfigGet{proto::ConfigKey::HoldCoils}, 13).key ==
        proto::ConfigKey::HoldCoils);
}

TEST_CASE("config value round-trips a negative value") {
  const proto::ConfigValue in{proto::ConfigKey::StepRateHz, proto::Status::BadValue, -1};
  const auto out = round_trip(in, 14);
  CHECK(out.key == in.key);
  CHECK(out.status == in.status);
  CHECK(out.value == in.value);
}

TEST_CASE("a frame does not decode as another message type") {
  const Bytes bytes = proto::test::wire(proto::Estop{3}, 0);
  proto::FrameReceiver rx;
  const auto frames = proto::test::feed(rx, bytes);
  REQUIRE(frames.size() == 1);
  proto::ConfigGet wrong{};
  CHECK_FALSE(proto::decode_frame(frames[0], wrong));
  proto::Estop right{};
  CHECK(proto::decode_frame(frames[0], right));
  CHECK(right.reason == 3);
}

TEST_CASE("frame writer numbers frames and wraps after 255") {
  proto::FrameWriter writer;
  proto::FrameReceiver rx;
  uint8_t buf[proto::kMaxWireFrame];
  for (int i = 0; i < 300; ++i) {
    const size_t n = writer.write(proto::Estop{static_cast<uint8_t>(i)}, buf, sizeof buf);
    REQUIRE(n > 0);
    const auto frames = proto::test::feed(rx, Bytes(buf, buf + n));
    REQUIRE(frames.size() == 1);
    CHECK(frames[0].header.seq == static_cast<uint8_t>(i));
  }
  CHECK(writer.next_seq() == static_cast<uint8_t>(300));
}

TEST_CASE("the encoder refuses an output buffer that is too small") {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t need = proto::encode_frame(proto::Hello{1, 2, 3, 0, {}}, 0, buf, sizeof buf);
  REQUIRE(need > 0);
  CHECK(proto::encode_frame(proto::Hello{1, 2, 3, 0, {}}, 0, buf, need - 1) == 0);
  CHECK(proto::encode_frame(proto::Hello{1, 2, 3, 0, {}}, 0, buf, 0) == 0);
  const uint8_t big[proto::kMaxPayload + 1] = {};
  CHECK(proto::encode_frame_raw(proto::MsgType::Heartbeat, 0, 0, big, sizeof big, buf,
                                sizeof buf) == 0);
}
