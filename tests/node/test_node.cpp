// The node state machine against a fake board and a fake host: nothing sleeps, time moves only
// through FakeHal::advance_*, and every reply is decoded off the wire the node wrote.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "tests/node/bench.hpp"

namespace gaitlab::node::test {
namespace {

using proto::MsgType;
using proto::NodeState;
using proto::Status;

TEST_CASE("node heartbeats before any HELLO", "[node]") {
  Bench b;
  b.node.poll();
  auto beats = b.host.take<proto::Heartbeat>();
  REQUIRE(beats.size() == 1);
  CHECK(beats[0].state == NodeState::NoSession);
  CHECK(beats[0].last_fault == proto::FaultCode::None);

  b.hal.overruns = 3;
  b.run_ms(350, false);
  beats = b.host.take<proto::Heartbeat>();
  REQUIRE(beats.size() == 3);  // at 100, 200 and 300 ms
  CHECK(beats[0].uptime_ms == 100);
  CHECK(beats[2].uptime_ms == 300);
  CHECK(beats[2].rx_overruns == 3);
  CHECK(beats[2].state == NodeState::NoSession);
  CHECK(b.node.state() == NodeState::NoSession);
  CHECK(b.hal.move_calls == 0);
}

TEST_CASE("handshake returns CAPABILITIES echoing the nonce", "[node]") {
  NodeConfig config;
  config.heartbeat_timeout_ms = 280;
  Bench b(stepper_board(), config);
  b.node.poll();
  b.host.discard();
  b.host.send(good_hello(0xCAFEF00D));
  b.node.poll();
  const auto caps = b.host.take_one<proto::Capabilities>();
  CHECK(caps.nonce_echo == 0xCAFEF00D);
  CHECK(caps.protocol_version == proto::kProtocolVersion);
  CHECK(caps.schema_hash == proto::kSchemaHash);
  CHECK(caps.robot == proto::RobotKind::Mega);
  CHECK(caps.fw_major == 1);
  CHECK(caps.fw_minor == 2);
  CHECK(caps.fw_patch == 3);
  CHECK(caps.reset_cause == 0x02);
  CHECK(caps.sensor == proto::SensorKind::Adxl345);
  CHECK(caps.accel_lsb_per_g == kLsbPerG);
  CHECK(caps.heartbeat_timeout_ms == 280);
  REQUIRE(caps.joint_count == 6);
  CHECK(caps.joints[5].kind == proto::JointKind::StepperSteps);
  CHECK(caps.joints[5].min == -kStepLimit);
  CHECK(caps.joints[5].max == kStepLimit);
  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.hal.count_events(Event::SessionStarted) == 1);
  CHECK(b.host.node_output_errors() == 0);
}

TEST_CASE("a HELLO of another protocol version is refused naming both versions", "[node]") {
  Bench b;
  b.node.poll();
  b.host.discard();

  const uint32_t their_schema = 0xA1B2C3D4;
  SECTION("in the frame header") {
    // A version-3 host whose HELLO payload happens to keep this version's 18-byte layout.
    const uint8_t foreign = proto::kProtocolVersion + 1;
    std::vector<uint8_t> payload(18, 0);
    payload[0] = foreign;
    for (int i = 0; i < 4; ++i) payload[1 + i] = static_cast<uint8_t>(their_schema >> (8 * i));
    b.host.send_with_version(foreign, MsgType::Hello, 77, payload);
    b.node.poll();
    const auto nack = b.host.take_one<proto::Nack>();
    CHECK(nack.ref_seq == 77);
    CHECK(nack.ref_type == MsgType::Hello);
    CHECK(nack.status == Status::VersionMismatch);
    CHECK(nack.board_version == proto::kProtocolVersion);
    CHECK(nack.host_version == foreign);
    CHECK(nack.board_schema == proto::kSchemaHash);
    CHECK(nack.host_schema == their_schema);
    CHECK(nack.owner_addr == 0);
    CHECK(nack.owner_port == 0);
  }
  SECTION("from a version-1 host, whose 9-byte HELLO does not decode as ours") {
    std::vector<uint8_t> payload{1, 0, 0, 0, 0, 0x34, 0x12, 0, 0};
    for (int i = 0; i < 4; ++i) payload[1 + i] = static_cast<uint8_t>(their_schema >> (8 * i));
    b.host.send_with_version(1, MsgType::Hello, 9, payload);
    b.node.poll();
    const auto nack = b.host.take_one<proto::Nack>();
    CHECK(nack.ref_seq == 9);
    CHECK(nack.status == Status::VersionMismatch);
    CHECK(nack.host_version == 1);
    // protocol_version and schema_hash keep their offsets in every version.
    CHECK(nack.host_schema == their_schema);
  }
  SECTION("in the HELLO payload") {
    b.host.send(proto::Hello{9, proto::kSchemaHash, 1, 0, {}});
    b.node.poll();
    const auto nack = b.host.take_one<proto::Nack>();
    CHECK(nack.status == Status::VersionMismatch);
    CHECK(nack.board_version == proto::kProtocolVersion);
    CHECK(nack.host_version == 9);
    CHECK(nack.host_schema == proto::kSchemaHash);
    CHECK(b.hal.last_event_detail(Event::SessionRefused) == 9);
  }
  CHECK(b.host.take<proto::Capabilities>().empty());
  CHECK(b.node.state() == NodeState::NoSession);
  CHECK(b.hal.count_events(Event::SessionRefused) == 1);
  CHECK(b.hal.count_events(Event::SessionStarted) == 0);
}

TEST_CASE("a HELLO with another schema hash is refused with SchemaMismatch", "[node]") {
  Bench b;
  b.node.poll();
  b.host.discard();
  const uint32_t their_schema = proto::kSchemaHash ^ 0x1;
  const uint8_t seq = b.host.send(proto::Hello{proto::kProtocolVersion, their_schema, 5, 0, {}});
  b.node.poll();
  const auto nack = b.host.take_one<proto::Nack>();
  CHECK(nack.ref_seq == seq);
  CHECK(nack.status == Status::SchemaMismatch);
  CHECK(nack.board_schema == proto::kSchemaHash);
  CHECK(nack.host_schema == their_schema);
  CHECK(nack.board_version == proto::kProtocolVersion);
  CHECK(nack.host_version == proto::kProtocolVersion);
  CHECK(b.node.state() == NodeState::NoSession);
}

TEST_CASE("a HELLO during a session restarts it and abandons the move in flight", "[node]") {
  Bench b;
  b.handshake(1);
  b.host.send(relative({500, 0, 0, 0, 0, 0}));
  b.run_ms(50, true);
  REQUIRE(b.node.state() == NodeState::Executing);
  const int stops_before = b.hal.stop_calls;
  CHECK(b.handshake(2).nonce_echo == 2);
  CHECK(b.hal.stop_calls > stops_before);
  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.hal.count_events(Event::SessionStarted) == 2);
  b.run_ms(600, true);
  CHECK(b.host.take<proto::SensorSample>().empty());
  CHECK(b.hal.position[0] < 500);
}

TEST_CASE("messages other than HELLO and HEARTBEAT without a session get NACK NoSession",
          "[node]") {
  Bench b;
  b.node.poll();
  b.host.discard();
  b.host.send(Bench::heartbeat());
  const uint8_t cmd_seq = b.host.send(relative({10, 0, 0, 0, 0, 0}));
  const uint8_t get_seq = b.host.send(proto::ConfigGet{proto::ConfigKey::StepRateHz});
  b.node.poll();
  const auto nacks = b.host.take<proto::Nack>();
  REQUIRE(nacks.size() == 2);
  CHECK(nacks[0].ref_seq == cmd_seq);
  CHECK(nacks[0].ref_type == MsgType::JointCommand);
  CHECK(nacks[0].status == Status::NoSession);
  CHECK(nacks[1].ref_seq == get_seq);
  CHECK(nacks[1].ref_type == MsgType::ConfigGet);
  CHECK(nacks[1].status == Status::NoSession);
  CHECK(b.host.take<proto::ConfigValue>().empty());
  CHECK(b.hal.move_calls == 0);
}

TEST_CASE("watchdog fires at 250 ms of silence and not at 249", "[node]") {
  Bench b;
  b.handshake();
  const int stops_before = b.hal.stop_calls;
  b.run_ms(249, false);
  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.host.take<proto::Fault>().empty());
  CHECK(b.hal.count_events(Event::LinkTimeout) == 0);

  b.run_ms(1, false);
  CHECK(b.node.state() == NodeState::NoSession);
  CHECK(b.hal.stop_calls > stops_before);
  const auto fault = b.host.take_one<proto::Fault>();
  CHECK(fault.code == proto::FaultCode::LinkTimeout);
  CHECK(fault.detail == 250);
  CHECK(b.hal.last_event_detail(Event::LinkTimeout) == 250);
  CHECK(b.node.last_fault() == proto::FaultCode::LinkTimeout);

  // Once: the node is out of the session and waits for a new HELLO.
  b.run_ms(500, false);
  CHECK(b.host.take<proto::Fault>().empty());
  const auto beats = b.host.take<proto::Heartbeat>();
  REQUIRE(!beats.empty());
  CHECK(beats.back().state == NodeState::NoSession);
  CHECK(beats.back().last_fault == proto::FaultCode::LinkTimeout);
  b.handshake();
  CHECK(b.node.state() == NodeState::Ready);
}

TEST_CASE("host heartbeats keep the session alive past 1 s", "[node]") {
  Bench b;
  b.handshake();
  b.run_ms(1500, true);
  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.host.take<proto::Fault>().empty());
  const auto beats = b.host.take<proto::Heartbeat>();
  CHECK(beats.size() == 15);
  CHECK(beats.back().state == NodeState::Ready);
  CHECK(b.host.take<proto::Ack>().empty());  // host heartbeats get no reply
  CHECK(b.host.take<proto::Nack>().empty());
}

TEST_CASE("a relative command moves by the delta and its SENSOR_SAMPLE follows the motion",
          "[node]") {
  Bench b;
  b.hal.set_position(0, 200);
  b.hal.set_position(1, -300);
  b.handshake();
  b.hal.accel = {3, -4, 250};

  const uint8_t seq = b.host.send(relative({100, -50, 0, 0, 0, 0}));
  b.run_ms(1, true);
  CHECK(b.node.state() == NodeState::Executing);
  CHECK(b.hal.target[0] == 300);
  CHECK(b.hal.target[1] == -350);

  // 100 units at 1000 units/s: 100 ms of travel, no reply before the joints arrive.
  b.run_ms(50, true);
  CHECK(b.hal.joints_busy());
  CHECK(b.host.take<proto::SensorSample>().empty());

  b.run_until([&] { return b.node.state() == NodeState::Ready; }, 200);
  CHECK(b.hal.position[0] == 300);
  CHECK(b.hal.position[1] == -350);
  const auto first = b.host.take_one<proto::SensorSample>();
  CHECK(first.command_seq == seq);
  CHECK(first.positions[0] == 300);
  CHECK(first.positions[1] == -350);
  CHECK((first.flags & proto::kSampleMoved) != 0);

  // Second command: inspect the sample itself.
  const uint8_t seq2 = b.host.send(relative({-100, 0, 0, 0, 0, 0}));
  CHECK(seq2 != seq);
  b.run_ms(99, true);
  CHECK(b.host.take<proto::SensorSample>().empty());
  b.run_ms(2, true);
  const auto sample = b.host.take_one<proto::SensorSample>();
  CHECK(sample.command_seq == seq2);
  CHECK((sample.flags & proto::kSampleMoved) != 0);
  CHECK((sample.flags & proto::kSampleClamped) == 0);
  CHECK((sample.flags & proto::kSampleSensorFault) == 0);
  REQUIRE(sample.joint_count == 6);
  CHECK(sample.positions[0] == 200);
  CHECK(sample.positions[1] == -350);
  CHECK(sample.accel_raw[0] == 3);
  CHECK(sample.accel_raw[1] == -4);
  CHECK(sample.accel_raw[2] == 250);
  CHECK(sample.accel_lsb_per_g == kLsbPerG);
  CHECK(sample.device_time_us == b.hal.micros());
  CHECK(b.node.state() == NodeState::Ready);
}

TEST_CASE("the sample waits for the command's duration even when the joints arrive early",
          "[node]") {
  Bench b;
  b.handshake();
  const uint8_t seq = b.host.send(relative({10, 0, 0, 0, 0, 0}, 300));
  b.run_ms(1, true);
  CHECK(b.hal.last_duration_ms == 300);
  b.run_ms(50, true);
  CHECK_FALSE(b.hal.joints_busy());  // 10 units take 10 ms
  b.run_ms(249, true);               // 299 ms after the poll that started it
  CHECK(b.host.take<proto::SensorSample>().empty());
  CHECK(b.node.state() == NodeState::Executing);
  b.run_ms(1, true);
  const auto sample = b.host.take_one<proto::SensorSample>();
  CHECK(sample.command_seq == seq);
  CHECK(b.node.state() == NodeState::Ready);
}

TEST_CASE("a command that leaves every joint where it was is not flagged moved", "[node]") {
  Bench b;
  b.hal.set_position(2, 40);
  b.handshake();
  b.host.send(command(proto::CommandMode::AbsoluteSteps, {0, 0, 40, 0, 0, 0}));
  b.run_ms(2, true);
  const auto sample = b.host.take_one<proto::SensorSample>();
  CHECK((sample.flags & proto::kSampleMoved) == 0);
  CHECK(sample.positions[2] == 40);
}

TEST_CASE("targets beyond a soft limit are clamped, flagged, and the joint never passes it",
          "[node]") {
  Bench b;
  b.hal.set_position(0, 1000);
  b.hal.set_position(3, -1000);
  b.handshake();

  b.host.send(relative({500, 0, 0, -32000, 0, 0}));
  b.run_ms(1, true);
  CHECK(b.hal.target[0] == kStepLimit);
  CHECK(b.hal.target[3] == -kStepLimit);
  CHECK(b.hal.last_event_detail(Event::Clamped) == 0b1001);
  b.run_until([&] { return b.node.state() == NodeState::Ready; }, 500);
  const auto sample = b.host.take_one<proto::SensorSample>();
  CHECK((sample.flags & proto::kSampleClamped) != 0);
  CHECK((sample.flags & proto::kSampleMoved) != 0);
  CHECK(sample.positions[0] == kStepLimit);
  CHECK(sample.positions[3] == -kStepLimit);
  CHECK(b.hal.highest[0] == kStepLimit);
  CHECK(b.hal.lowest[3] == -kStepLimit);

  // An absolute target past the limit on a servo board clamps the same way.
  Bench s(servo_board());
  for (size_t i = 0; i < 6; ++i) s.hal.set_position(i, 1500);
  s.handshake();
  s.host.send(command(proto::CommandMode::AbsoluteMicros, {3000, 1500, 1500, 1500, 1500, 100}));
  s.run_ms(1, true);
  CHECK(s.node.state() == NodeState::Executing);
  s.run_until([&] { return s.node.state() == NodeState::Ready; }, 3000);
  const auto servo = s.host.take_one<proto::SensorSample>();
  CHECK((servo.flags & proto::kSampleClamped) != 0);
  CHECK(servo.positions[0] == 2500);
  CHECK(servo.positions[5] == 500);
  CHECK(s.hal.highest[0] == 2500);
  CHECK(s.hal.lowest[5] == 500);
}

TEST_CASE("an e-stop latches: no motion until CLEAR_ESTOP", "[node]") {
  Bench b;
  b.handshake();
  const int stops_before = b.hal.stop_calls;
  const uint8_t estop_seq = b.host.send(proto::Estop{7});
  b.run_ms(1, true);
  const auto ack = b.host.take_one<proto::Ack>();
  CHECK(ack.ref_seq == estop_seq);
  CHECK(ack.ref_type == MsgType::Estop);
  CHECK(ack.status == Status::Ok);
  CHECK(b.hal.stop_calls > stops_before);
  CHECK(b.node.state() == NodeState::Estopped);
  CHECK(b.hal.last_event_detail(Event::Estop) == 7);

  const uint8_t cmd_seq = b.host.send(relative({100, 0, 0, 0, 0, 0}));
  b.run_ms(1, true);
  const auto sample = b.host.take_one<proto::SensorSample>();
  CHECK(sample.command_seq == cmd_seq);
  CHECK((sample.flags & proto::kSampleEstopped) != 0);
  CHECK((sample.flags & proto::kSampleMoved) == 0);
  CHECK(b.hal.move_calls == 0);

  // Neither a reconnect nor a link timeout releases the latch.
  b.handshake();
  CHECK(b.node.state() == NodeState::Estopped);
  b.run_ms(300, false);
  CHECK(b.node.state() == NodeState::NoSession);
  b.handshake();
  CHECK(b.node.state() == NodeState::Estopped);

  const uint8_t clear_seq = b.host.send(proto::ClearEstop{});
  b.run_ms(1, true);
  const auto cleared = b.host.take_one<proto::Ack>();
  CHECK(cleared.ref_seq == clear_seq);
  CHECK(cleared.status == Status::Ok);
  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.hal.count_events(Event::EstopCleared) == 1);

  b.host.send(relative({100, 0, 0, 0, 0, 0}));
  b.run_ms(1, true);
  CHECK(b.hal.move_calls == 1);
  CHECK(b.node.state() == NodeState::Executing);
}

TEST_CASE("an e-stop during a move stops it and still answers the command once", "[node]") {
  Bench b;
  b.handshake();
  const uint8_t cmd_seq = b.host.send(relative({500, 0, 0, 0, 0, 0}));
  b.run_ms(100, true);
  CHECK(b.node.state() == NodeState::Executing);
  b.host.send(proto::Estop{1});
  b.run_ms(1, true);
  const int16_t stopped_at = b.hal.position[0];
  CHECK(stopped_at < 500);
  b.run_ms(600, true);
  CHECK(b.hal.position[0] == stopped_at);
  const auto samples = b.host.take<proto::SensorSample>();
  REQUIRE(samples.size() == 1);
  CHECK(samples[0].command_seq == cmd_seq);
  CHECK((samples[0].flags & proto::kSampleEstopped) != 0);
  CHECK((samples[0].flags & proto::kSampleMoved) != 0);
  CHECK(b.host.take_one<proto::Ack>().ref_type == MsgType::Estop);
}

TEST_CASE("a command while another is executing is refused with Busy", "[node]") {
  Bench b;
  b.handshake();
  const uint8_t first = b.host.send(relative({200, 0, 0, 0, 0, 0}));
  b.run_ms(1, true);
  const uint8_t second = b.host.send(relative({-200, 0, 0, 0, 0, 0}));
  b.run_ms(1, true);
  const auto nack = b.host.take_one<proto::Nack>();
  CHECK(nack.ref_seq == second);
  CHECK(nack.ref_type == MsgType::JointCommand);
  CHECK(nack.status == Status::Busy);
  CHECK(b.hal.move_calls == 1);
  b.run_until([&] { return b.node.state() == NodeState::Ready; }, 500);
  const auto samples = b.host.take<proto::SensorSample>();
  REQUIRE(samples.size() == 1);
  CHECK(samples[0].command_seq == first);
  CHECK(samples[0].positions[0] == 200);
}

TEST_CASE("commands that do not fit the board are refused with the reason", "[node]") {
  Bench b;
  b.handshake();
  SECTION("wrong joint count") {
    const uint8_t seq = b.host.send(relative({1, 2, 3}));
    b.node.poll();
    const auto nack = b.host.take_one<proto::Nack>();
    CHECK(nack.ref_seq == seq);
    CHECK(nack.status == Status::BadJointCount);
  }
  SECTION("microsecond mode on stepper joints") {
    b.host.send(command(proto::CommandMode::AbsoluteMicros, {1500, 1500, 1500, 1500, 1500, 1500}));
    b.node.poll();
    CHECK(b.host.take_one<proto::Nack>().status == Status::BadMode);
  }
  SECTION("payload that does not decode") {
    b.host.send_with_version(proto::kProtocolVersion, MsgType::JointCommand, 42, {0, 0, 0});
    b.node.poll();
    const auto nack = b.host.take_one<proto::Nack>();
    CHECK(nack.ref_seq == 42);
    CHECK(nack.status == Status::BadPayload);
  }
  CHECK(b.hal.move_calls == 0);
  CHECK(b.node.state() == NodeState::Ready);

  Bench s(servo_board());
  s.handshake();
  s.host.send(command(proto::CommandMode::AbsoluteSteps, {1500, 1500, 1500, 1500, 1500, 1500}));
  s.node.poll();
  CHECK(s.host.take_one<proto::Nack>().status == Status::BadMode);
  CHECK(s.hal.move_calls == 0);
}

TEST_CASE("relative offsets on a servo board move in microseconds, and zero offsets only sample", "[node]") {
  Bench s(servo_board());
  for (size_t i = 0; i < 6; ++i) s.hal.set_position(i, 1500);
  s.handshake();
  s.host.send(relative({0, 0, 0, 0, 0, 0}));
  s.run_ms(1, true);
  s.run_until([&] { return s.node.state() == NodeState::Ready; }, 3000);
  const auto still = s.host.take_one<proto::SensorSample>();
  CHECK(still.positions[0] == 1500);
  CHECK((still.flags & proto::kSampleMoved) == 0);
  s.host.send(relative({100, 0, 0, 0, 0, -50}));
  s.run_ms(1, true);
  s.run_until([&] { return s.node.state() == NodeState::Ready; }, 3000);
  const auto moved = s.host.take_one<proto::SensorSample>();
  CHECK(moved.positions[0] == 1600);
  CHECK(moved.positions[5] == 1450);
}

TEST_CASE("micros wrap-around near 2^32 does not fire the watchdog early", "[node]") {
  // The clock wraps 50 ms into the session.
  Bench b(stepper_board(), NodeConfig(), 0xFFFFFFFFu - 50000u);
  b.node.poll();
  b.handshake();
  b.run_ms(249, false);
  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.host.take<proto::Fault>().empty());
  CHECK(b.hal.micros() < 1000000u);  // really past the wrap
  b.run_ms(1, false);
  CHECK(b.node.state() == NodeState::NoSession);
  CHECK(b.host.take_one<proto::Fault>().detail == 250);

  // Heartbeats and commands keep their timing across the wrap as well.
  Bench c(stepper_board(), NodeConfig(), 0xFFFFFFFFu - 30000u);
  c.handshake();
  const uint8_t seq = c.host.send(relative({100, 0, 0, 0, 0, 0}));
  c.run_ms(99, true);
  CHECK(c.host.take<proto::SensorSample>().empty());
  c.run_ms(2, true);
  CHECK(c.host.take_one<proto::SensorSample>().command_seq == seq);
  c.run_ms(900, true);
  CHECK(c.host.take<proto::Heartbeat>().size() == 10);
  CHECK(c.node.state() == NodeState::Ready);
}

TEST_CASE("garbage bytes are counted in heartbeat bad_frames and the session survives", "[node]") {
  Bench b;
  b.handshake();
  b.host.send_bytes({0x13, 0x37, 0xFF, 0x42, 0x00});  // noise, then a delimiter
  // A real frame with one bit flipped fails its CRC.
  FakeHal scratch;
  HostPeer encoder(scratch);
  encoder.send(Bench::heartbeat());
  std::vector<uint8_t> corrupt(scratch.to_node.begin(), scratch.to_node.end());
  corrupt[3] ^= 0x10;
  b.host.send_bytes(corrupt);
  b.run_ms(150, true);

  CHECK(b.node.state() == NodeState::Ready);
  CHECK(b.hal.count_events(Event::BadFrame) == 2);
  CHECK(b.hal.last_event_detail(Event::BadFrame) == 2);
  const auto beats = b.host.take<proto::Heartbeat>();
  REQUIRE(!beats.empty());
  CHECK(beats.back().bad_frames == 2);

  b.host.send(relative({5, 0, 0, 0, 0, 0}));
  b.run_ms(20, true);
  CHECK(b.host.take<proto::SensorSample>().size() == 1);
}

TEST_CASE("frames of another protocol version other than HELLO are dropped and counted",
          "[node]") {
  Bench b;
  b.handshake();
  b.host.send_with_version(proto::kProtocolVersion + 1, MsgType::ConfigGet, 3, {1});
  b.run_ms(1, true);
  CHECK(b.host.take<proto::ConfigValue>().empty());
  CHECK(b.host.take<proto::Nack>().empty());
  CHECK(b.node.dropped_frames() == 1);
  b.run_ms(100, true);
  CHECK(b.host.take<proto::Heartbeat>().back().bad_frames == 1);
  CHECK(b.node.state() == NodeState::Ready);
}

TEST_CASE("a message type the node does not take gets NACK UnknownType", "[node]") {
  Bench b;
  b.handshake();
  proto::SensorSample s{};
  const uint8_t seq = b.host.send(s);
  b.node.poll();
  const auto nack = b.host.take_one<proto::Nack>();
  CHECK(nack.ref_seq == seq);
  CHECK(nack.ref_type == MsgType::SensorSample);
  CHECK(nack.status == Status::UnknownType);
}

TEST_CASE("tilt beyond the limit trips a FAULT and stops the motors", "[node]") {
  NodeConfig config;
  config.tilt_limit_deg = 30;
  Bench b(stepper_board(), config);
  b.handshake();
  // 20 degrees off vertical: inside the limit.
  const double g = kLsbPerG;
  const double tilt_rad = 20 * std::numbers::pi / 180;
  b.hal.accel = {static_cast<int16_t>(std::lround(g * std::sin(tilt_rad))), 0,
                 static_cast<int16_t>(std::lround(g * std::cos(tilt_rad)))};
  b.run_ms(300, true);
  CHECK(b.host.take<proto::Fault>().empty());
  CHECK(b.node.state() == NodeState::Ready);

  const uint8_t seq = b.host.send(relative({800, 0, 0, 0, 0, 0}));
  b.run_ms(50, true);
  CHECK(b.node.state() == NodeState::Executing);
  const int stops_before = b.hal.stop_calls;
  // 45 degrees: the next periodic check trips while the joint is still travelling.
  b.hal.accel = {181, 0, 181};
  b.run_until([&] { return b.node.state() != NodeState::Executing; }, 150);
  CHECK(b.node.state() == NodeState::Faulted);
  CHECK(b.hal.stop_calls > stops_before);
  const auto fault = b.host.take_one<proto::Fault>();
  CHECK(fault.code == proto::FaultCode::Tilt);
  CHECK(fault.detail == 45);
  // The interrupted command still gets its one reply.
  const auto nack = b.host.take_one<proto::Nack>();
  CHECK(nack.ref_seq == seq);
  CHECK(nack.status == Status::Faulted);
  const int16_t stopped_at = b.hal.position[0];
  b.run_ms(200, true);
  CHECK(b.hal.position[0] == stopped_at);
  CHECK(b.hal.last_event_detail(Event::Fault) == static_cast<int>(proto::FaultCode::Tilt));

  // Faulted refuses motion until cleared.
  b.host.send(relative({1, 0, 0, 0, 0, 0}));
  b.run_ms(1, true);
  CHECK(b.host.take_one<proto::Nack>().status == Status::Faulted);
  b.hal.accel = {0, 0, 256};
  b.host.send(proto::ClearEstop{});
  b.run_ms(1, true);
  CHECK(b.node.state() == NodeState::Ready);
}

TEST_CASE("upside down trips the tilt limit even at 90 degrees", "[node]") {
  NodeConfig config;
  config.tilt_limit_deg = 90;
  Bench b(stepper_board(), config);
  b.handshake();
  b.hal.accel = {256, 0, 0};  // lying on its side: exactly 90, not beyond
  b.run_ms(150, true);
  CHECK(b.node.state() == NodeState::Ready);
  b.hal.accel = {10, 0, -250};
  b.run_ms(150, true);
  CHECK(b.node.state() == NodeState::Faulted);
  CHECK(b.host.take_one<proto::Fault>().detail > 170);
}

TEST_CASE("a failed accelerometer read flags the sample and raises SensorRead", "[node]") {
  Bench b;
  b.handshake();
  b.hal.accel_ok = false;
  const uint8_t seq = b.host.send(relative({10, 0, 0, 0, 0, 0}));
  b.run_ms(30, true);
  const auto sample = b.host.take_one<proto::SensorSample>();
  CHECK(sample.command_seq == seq);
  CHECK((sample.flags & proto::kSampleSensorFault) != 0);
  CHECK(b.host.take_one<proto::Fault>().code == proto::FaultCode::SensorRead);
  CHECK(b.node.state() == NodeState::Faulted);
  // A new HELLO recovers from a fault.
  b.hal.accel_ok = true;
  b.handshake();
  CHECK(b.node.state() == NodeState::Ready);
}

}  // namespace
}  // namespace gaitlab::node::test
