// The node's link-facing guarantees against a fake board and a fake host: every session starts
// from the board's defaults, the watchdog stays bounded, a flood cannot stall the main loop, and a
// retransmitted command runs once.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <vector>

#include "tests/node/bench.hpp"

namespace gaitlab::node::test {
namespace {

using proto::ConfigKey;
using proto::MsgType;
using proto::NodeState;
using proto::Status;

TEST_CASE("config set and get check values and keys", "[node]") {
  Bench b;
  b.handshake();

  auto v = config_get(b, ConfigKey::HeartbeatTimeoutMs);
  CHECK(v.status == Status::Ok);
  CHECK(v.value == 250);

  v = config_round_trip(b, {ConfigKey::HeartbeatTimeoutMs, 200});
  CHECK(v.status == Status::Ok);
  CHECK(v.value == 200);
  CHECK(b.node.config().heartbeat_timeout_ms == 200);

  v = config_round_trip(b, {ConfigKey::StepRateHz, 2000});
  CHECK(v.status == Status::Ok);
  REQUIRE(!b.hal.applied.empty());
  CHECK(b.hal.applied.back() == std::make_pair(ConfigKey::StepRateHz, int32_t{2000}));
  v = config_round_trip(b, {ConfigKey::StepRateHz, 0});
  CHECK(v.status == Status::BadValue);
  CHECK(v.value == 2000);
  b.hal.accept_config = false;
  v = config_round_trip(b, {ConfigKey::StepRateHz, 800});
  CHECK(v.status == Status::BadValue);
  CHECK(v.value == 2000);
  b.hal.accept_config = true;

  CHECK(config_round_trip(b, {ConfigKey::HoldCoils, 1}).status == Status::Ok);
  CHECK(config_get(b, ConfigKey::HoldCoils).value == 1);
  CHECK(config_round_trip(b, {ConfigKey::HoldCoils, 2}).status == Status::BadValue);
  CHECK(config_round_trip(b, {ConfigKey::TiltLimitDeg, 90}).status == Status::Ok);
  CHECK(config_round_trip(b, {ConfigKey::TiltLimitDeg, 91}).status == Status::BadValue);
  CHECK(config_round_trip(b, {ConfigKey::TiltLimitDeg, -1}).status == Status::BadValue);
  CHECK(config_get(b, ConfigKey::TiltLimitDeg).value == 90);

  const auto unknown = static_cast<ConfigKey>(99);
  v = config_round_trip(b, {unknown, 1});
  CHECK(v.key == unknown);
  CHECK(v.status == Status::UnknownKey);
  CHECK(config_get(b, unknown).status == Status::UnknownKey);

  // The new timeout governs this session's watchdog.
  b.run_ms(199, false);
  CHECK(b.node.state() == NodeState::Ready);
  b.run_ms(1, false);
  CHECK(b.node.state() == NodeState::NoSession);
}

TEST_CASE("the watchdog accepts 50 to 300 ms only and keeps its value otherwise", "[node]") {
  Bench b;
  b.handshake();
  for (int32_t bad : {-1, 0, 49, 301, 5000, 65536}) {
    INFO("value " << bad);
    const auto v = config_round_trip(b, {ConfigKey::HeartbeatTimeoutMs, bad});
    CHECK(v.status == Status::BadValue);
    CHECK(v.value == 250);
  }
  CHECK(config_round_trip(b, {ConfigKey::HeartbeatTimeoutMs, 50}).status == Status::Ok);
  const auto v = config_round_trip(b, {ConfigKey::HeartbeatTimeoutMs, kMaxHeartbeatTimeoutMs});
  CHECK(v.status == Status::Ok);
  CHECK(v.value == 300);

  // The most a host can configure: the motors stop 300 ms after it falls silent, not later.
  b.host.send(relative({1000, 0, 0, 0, 0, 0}));
  b.run_ms(1, false);
  REQUIRE(b.node.state() == NodeState::Executing);
  const int stops_before = b.hal.stop_calls;
  b.run_ms(299, false);
  CHECK(b.node.state() == NodeState::Executing);
  b.run_ms(1, false);
  CHECK(b.node.state() == NodeState::NoSession);
  CHECK(b.hal.stop_calls > stops_before);
  CHECK(b.host.take_one<proto::Fault>().detail == 300);
}

TEST_CASE("a board built with a default watchdog outside 50..300 ms runs the nearest bound", "[node]") {
  for (const auto& [built, runs] : {std::pair<uint16_t, int32_t>{5000, 300}, {10, 50}}) {
    INFO("built with " << built);
    NodeConfig config;
    config.heartbeat_timeout_ms = built;
    Bench b(stepper_board(), config);
    b.handshake();
    CHECK(config_round_trip(b, {ConfigKey::HeartbeatTimeoutMs, 0}).value == runs);
  }
}

TEST_CASE("every accepted HELLO starts the session with the board's defaults", "[node]") {
  NodeConfig defaults;
  defaults.heartbeat_timeout_ms = 200;
  defaults.tilt_limit_deg = 30;
  defaults.step_rate_hz = 400;
  defaults.hold_coils = 0;
  Bench b(stepper_board(), defaults);
  b.handshake();
  // What one client leaves behind...
  CHECK(config_round_trip(b, {ConfigKey::HeartbeatTimeoutMs, 300}).status == Status::Ok);
  CHECK(config_round_trip(b, {ConfigKey::TiltLimitDeg, 0}).status == Status::Ok);
  CHECK(config_round_trip(b, {ConfigKey::StepRateHz, 1500}).status == Status::Ok);
  CHECK(config_round_trip(b, {ConfigKey::HoldCoils, 1}).status == Status::Ok);
  b.hal.applied.clear();

  SECTION("after a reconnect") {}
  SECTION("after its link timed out") {
    b.run_ms(300, false);
    REQUIRE(b.node.state() == NodeState::NoSession);
  }
  // ...the next one does not inherit.
  CHECK(b.handshake().heartbeat_timeout_ms == 200);
  CHECK(config_get(b, ConfigKey::HeartbeatTimeoutMs).value == 200);
  CHECK(config_get(b, ConfigKey::TiltLimitDeg).value == 30);
  CHECK(config_get(b, ConfigKey::StepRateHz).value == 400);
  CHECK(config_get(b, ConfigKey::HoldCoils).value == 0);
  // The board acts on the rate and the coils itself, so it is told.
  const std::vector<std::pair<ConfigKey, int32_t>> reapplied{{ConfigKey::StepRateHz, 400},
                                                             {ConfigKey::HoldCoils, 0}};
  CHECK(b.hal.applied == reapplied);
  b.run_ms(199, false);
  CHECK(b.node.state() == NodeState::Ready);
  b.run_ms(1, false);
  CHECK(b.node.state() == NodeState::NoSession);

  // Nothing changed: nothing is re-applied.
  b.hal.applied.clear();
  b.handshake();
  CHECK(b.hal.applied.empty());
}

TEST_CASE("a setting the board cannot take back is reported as what it runs", "[node]") {
  Bench b;
  b.handshake();
  CHECK(config_round_trip(b, {ConfigKey::StepRateHz, 1500}).status == Status::Ok);
  b.hal.accept_config = false;
  b.handshake();
  CHECK(config_get(b, ConfigKey::StepRateHz).value == 1500);
  b.hal.accept_config = true;
  b.handshake();
  CHECK(config_get(b, ConfigKey::StepRateHz).value == NodeConfig().step_rate_hz);
}

TEST_CASE("one poll takes at most kRxBytesPerPoll and says when input is left", "[node]") {
  Bench b;
  for (int i = 0; i < 20; ++i) b.host.send(Bench::heartbeat());
  b.host.send(good_hello());
  const size_t queued = b.hal.to_node.size();
  REQUIRE(queued > 2 * kRxBytesPerPoll);
  CHECK(b.node.poll());
  CHECK(b.hal.to_node.size() == queued - kRxBytesPerPoll);
  CHECK(b.hal.largest_read_cap <= kRxChunk);
  // The last poll is the one that finds the input used up before its budget.
  size_t polls = 1;  // the one above
  for (bool more = true; more; ++polls) more = b.node.poll();
  CHECK(polls == queued / kRxBytesPerPoll + 1);
  CHECK(b.hal.to_node.empty());
  CHECK(b.host.take<proto::Capabilities>().size() == 1);
  CHECK(b.node.rx_counters().frames_ok == 21);
}

TEST_CASE("a line that never goes quiet cannot keep poll from returning or delay heartbeats",
          "[node]") {
  Bench b;
  b.handshake();
  SECTION("host heartbeats back to back") { b.hal.endless = HostPeer::wire(Bench::heartbeat()); }
  SECTION("HELLOs back to back, each answered") { b.hal.endless = HostPeer::wire(good_hello()); }
  SECTION("garbage") { b.hal.endless = {0x13, 0x37, 0x00, 0xFF, 0x42, 0x42, 0x00}; }
  b.hal.endless_limit = 1000 * kRxBytesPerPoll;
  size_t most_per_poll = 0;
  for (int ms = 0; ms < 1000; ++ms) {
    b.hal.advance_ms(1);
    const size_t before = b.hal.bytes_read;
    b.node.poll();
    most_per_poll = std::max(most_per_poll, b.hal.bytes_read - before);
  }
  CHECK(most_per_poll <= kRxBytesPerPoll);
  const auto beats = b.host.take<proto::Heartbeat>();
  REQUIRE(beats.size() == 10);
  for (size_t i = 0; i < beats.size(); ++i) CHECK(beats[i].uptime_ms == 100 * (i + 1));
  CHECK(b.host.node_output_errors() == 0);
}

TEST_CASE("every heartbeat carries the board's link challenge", "[node]") {
  Bench b;
  b.node.poll();
  CHECK(b.host.take_one<proto::Heartbeat>().challenge == 0);
  b.hal.challenge = 0xA5C3F00D;
  b.run_ms(100, false);
  CHECK(b.host.take_one<proto::Heartbeat>().challenge == 0xA5C3F00D);
}

TEST_CASE("a retransmitted relative move runs once", "[node]") {
  Bench b;
  b.handshake();
  const auto move = relative({100, 0, 0, 0, 0, 0});
  const uint8_t seq = b.host.send(move);
  b.run_until([&] { return b.node.state() == NodeState::Ready && b.hal.move_calls == 1; }, 300);
  const auto first = b.host.take_one<proto::SensorSample>();
  // The host lost that sample and sends the command again.
  b.host.resend(move, seq);
  b.run_ms(300, true);
  const auto again = b.host.take_one<proto::SensorSample>();
  CHECK(b.hal.move_calls == 1);
  CHECK(b.hal.position[0] == 100);
  CHECK(again.command_seq == seq);
  CHECK(again.positions[0] == 100);
  CHECK(again.flags == first.flags);
  CHECK((again.flags & proto::kSampleMoved) != 0);
  CHECK(again.sample_counter == first.sample_counter + 1);  // fresh, not a copy
  CHECK(again.device_time_us > first.device_time_us);
  CHECK(b.host.take<proto::Nack>().empty());
}

TEST_CASE("a retransmission of the command still executing gets no second reply and no Busy",
          "[node]") {
  Bench b;
  b.handshake();
  const auto move = relative({200, 0, 0, 0, 0, 0});
  const uint8_t seq = b.host.send(move);
  b.run_ms(50, true);
  REQUIRE(b.node.state() == NodeState::Executing);
  b.host.resend(move, seq);
  b.run_ms(1, true);
  CHECK(b.host.take<proto::Nack>().empty());
  CHECK(b.host.take<proto::SensorSample>().empty());
  b.run_until([&] { return b.node.state() == NodeState::Ready; }, 500);
  const auto samples = b.host.take<proto::SensorSample>();
  REQUIRE(samples.size() == 1);
  CHECK(samples[0].command_seq == seq);
  CHECK(samples[0].positions[0] == 200);
  CHECK(b.hal.move_calls == 1);
}

TEST_CASE("a finished command's retransmission is answered with its Clamped and Moved flags, "
          "across a new HELLO", "[node]") {
  Bench b;
  b.hal.set_position(0, 1000);
  b.handshake();
  const auto move = relative({500, 0, 0, 0, 0, 0});
  const uint8_t seq = b.host.send(move);
  b.run_ms(100, true);
  const auto first = b.host.take_one<proto::SensorSample>();
  REQUIRE(first.flags == (proto::kSampleClamped | proto::kSampleMoved));
  b.handshake();  // a host that reconnected before it saw the reply
  b.host.resend(move, seq);
  b.run_ms(1, true);
  const auto again = b.host.take_one<proto::SensorSample>();
  CHECK(again.command_seq == seq);
  CHECK(again.flags == (proto::kSampleClamped | proto::kSampleMoved));
  CHECK(again.positions[0] == kStepLimit);
  CHECK(b.hal.move_calls == 1);
}

TEST_CASE("without the retransmit flag, or with another seq, the same command runs again",
          "[node]") {
  Bench b;
  b.handshake();
  const auto move = relative({100, 0, 0, 0, 0, 0});
  const uint8_t seq = b.host.send(move);
  b.run_ms(150, true);
  REQUIRE(b.host.take_one<proto::SensorSample>().command_seq == seq);

  SECTION("same seq, no flag") { b.host.resend(move, seq, 0); }
  SECTION("flagged, but not the last command's seq") {
    b.host.resend(move, static_cast<uint8_t>(seq - 1));
  }
  b.run_ms(150, true);
  CHECK(b.host.take<proto::SensorSample>().size() == 1);
  CHECK(b.hal.move_calls == 2);
  CHECK(b.hal.position[0] == 200);
}

TEST_CASE("a retransmitted command that an e-stop or a fault cut short is answered as it was, "
          "and does not move", "[node]") {
  NodeConfig config;
  config.tilt_limit_deg = 30;
  Bench b(stepper_board(), config);
  b.handshake();
  const auto move = relative({500, 0, 0, 0, 0, 0});
  const uint8_t seq = b.host.send(move);
  b.run_ms(100, true);
  REQUIRE(b.node.state() == NodeState::Executing);
  SECTION("e-stop") {
    b.host.send(proto::Estop{1});
    b.run_ms(1, true);
    const auto cut = b.host.take_one<proto::SensorSample>();
    b.host.send(proto::ClearEstop{});
    b.run_ms(1, true);
    REQUIRE(b.node.state() == NodeState::Ready);
    b.host.resend(move, seq);
    b.run_ms(1, true);
    const auto again = b.host.take_one<proto::SensorSample>();
    CHECK(again.flags == cut.flags);
    CHECK((again.flags & proto::kSampleEstopped) != 0);
  }
  SECTION("fault") {
    b.hal.accel = {181, 0, 181};  // 45 degrees
    b.run_until([&] { return b.node.state() == NodeState::Faulted; }, 150);
    REQUIRE(b.host.take_one<proto::Nack>().status == Status::Faulted);
    b.hal.accel = {0, 0, 256};
    b.handshake();
    b.host.resend(move, seq);
    b.run_ms(1, true);
    const auto nack = b.host.take_one<proto::Nack>();
    CHECK(nack.ref_seq == seq);
    CHECK(nack.status == Status::Faulted);
    CHECK(b.host.take<proto::SensorSample>().empty());
  }
  const int16_t stopped_at = b.hal.position[0];
  b.run_ms(600, true);
  CHECK(b.hal.move_calls == 1);
  CHECK(b.hal.position[0] == stopped_at);
}

TEST_CASE("a frame that does not fit the TX buffer is not sent at all, and is counted", "[node]") {
  Bench b;
  b.node.poll();
  b.host.discard();
  // Room for a HEARTBEAT but not for CAPABILITIES: the answer to HELLO is lost whole.
  b.hal.tx_room = 30;
  const int writes_before = b.hal.serial_writes;
  b.host.send(good_hello());
  b.node.poll();
  CHECK(b.host.take<proto::Capabilities>().empty());
  CHECK(b.hal.serial_writes == writes_before);  // not one byte of it was queued
  CHECK(b.node.tx_short_writes() == 1);
  CHECK(b.host.node_output_errors() == 0);      // the host's receiver saw no broken frame
  // With room again the next HELLO is answered in full.
  b.hal.tx_room = std::numeric_limits<size_t>::max();
  b.host.send(good_hello(7));
  b.node.poll();
  CHECK(b.host.take_one<proto::Capabilities>().nonce_echo == 7);
  CHECK(b.node.tx_short_writes() == 1);
}

}  // namespace
}  // namespace gaitlab::node::test
