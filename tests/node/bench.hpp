#pragma once
// The node under test on a fake board with a fake host: boards, command builders and the Bench that
// runs the node one simulated millisecond at a time. Shared by the test_node*.cpp files.
#include <catch2/catch.hpp>

#include <cstdint>
#include <utility>
#include <vector>

#include "firmware/core/node.hpp"
#include "tests/node/fake_hal.hpp"
#include "tests/node/host_peer.hpp"

namespace gaitlab::node::test {

inline constexpr int16_t kStepLimit = 1024;
inline constexpr uint16_t kLsbPerG = 256;

inline BoardInfo stepper_board(uint8_t joints = 6) {
  BoardInfo info{};
  info.robot = proto::RobotKind::Mega;
  info.fw_major = 1;
  info.fw_minor = 2;
  info.fw_patch = 3;
  info.reset_cause = 0x02;
  info.sensor = proto::SensorKind::Adxl345;
  info.accel_lsb_per_g = kLsbPerG;
  info.up_axis = 2;
  info.up_sign = 1;
  info.joint_count = joints;
  for (uint8_t i = 0; i < joints; ++i) {
    info.joints[i] = {proto::JointKind::StepperSteps, static_cast<int16_t>(-kStepLimit),
                      kStepLimit};
  }
  return info;
}

inline BoardInfo servo_board() {
  BoardInfo info = stepper_board();
  info.robot = proto::RobotKind::Brat;
  info.sensor = proto::SensorKind::Mpu6050;
  for (uint8_t i = 0; i < info.joint_count; ++i) {
    info.joints[i] = {proto::JointKind::ServoMicros, 500, 2500};
  }
  return info;
}

inline proto::Hello good_hello(uint32_t nonce = 0x12345678) {
  return proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, nonce, 0, {}};
}

inline proto::JointCommand command(proto::CommandMode mode, std::vector<int16_t> targets,
                            uint16_t duration_ms = 0) {
  proto::JointCommand cmd{};
  cmd.mode = mode;
  cmd.duration_ms = duration_ms;
  cmd.count = static_cast<uint8_t>(targets.size());
  for (size_t i = 0; i < targets.size(); ++i) cmd.targets[i] = targets[i];
  return cmd;
}

inline proto::JointCommand relative(std::vector<int16_t> deltas, uint16_t duration_ms = 0) {
  return command(proto::CommandMode::RelativeSteps, std::move(deltas), duration_ms);
}

struct Bench {
  explicit Bench(const BoardInfo& board = stepper_board(), const NodeConfig& config = NodeConfig(),
                 uint32_t start_us = 0)
      : hal(start_us), info(board), node(hal, info, config), host(hal) {}

  // One poll per simulated millisecond; with host_heartbeats the host speaks every 100 ms.
  void run_ms(uint32_t ms, bool host_heartbeats) {
    for (uint32_t i = 0; i < ms; ++i) {
      if (host_heartbeats && (elapsed_ms_ % 100) == 0) host.send(heartbeat());
      hal.advance_ms(1);
      ++elapsed_ms_;
      node.poll();
    }
  }

  // Polls until `done` holds or `limit_ms` of simulated time have passed; returns the time taken.
  template <typename Pred>
  uint32_t run_until(Pred done, uint32_t limit_ms, bool host_heartbeats = true) {
    for (uint32_t t = 0; t < limit_ms; ++t) {
      if (done()) return t;
      run_ms(1, host_heartbeats);
    }
    FAIL("condition not reached within " << limit_ms << " ms");
    return limit_ms;
  }

  proto::Capabilities handshake(uint32_t nonce = 0x12345678) {
    host.send(good_hello(nonce));
    node.poll();
    const auto caps = host.take_one<proto::Capabilities>();
    host.discard();
    return caps;
  }

  static proto::Heartbeat heartbeat() {
    return proto::Heartbeat{proto::NodeState::NoSession, proto::FaultCode::None, 0, 0, 0, 0};
  }

  FakeHal hal;
  BoardInfo info;
  Node node;
  HostPeer host;

 private:
  uint32_t elapsed_ms_ = 0;
};

inline proto::ConfigValue config_round_trip(Bench& b, const proto::ConfigSet& set) {
  b.host.send(set);
  b.node.poll();
  return b.host.take_one<proto::ConfigValue>();
}

inline proto::ConfigValue config_get(Bench& b, proto::ConfigKey key) {
  b.host.send(proto::ConfigGet{key});
  b.node.poll();
  return b.host.take_one<proto::ConfigValue>();
}

}  // namespace gaitlab::node::test
