#include "firmware/pi/self_test.hpp"

#include <vector>

#include "common/frame.hpp"
#include "common/hmac_sha256.hpp"
#include "firmware/core/node.hpp"
#include "firmware/pi/brat_config.hpp"
#include "firmware/pi/brat_hal.hpp"
#include "firmware/pi/fakes/fake_i2c_bus.hpp"
#include "firmware/pi/fakes/fake_ssc32.hpp"
#include "firmware/pi/fakes/scripted_link.hpp"
#include "firmware/pi/mpu6050.hpp"
#include "firmware/pi/ssc32_driver.hpp"

namespace gaitlab::pi {
namespace {

bool check_config(std::string& failure) {
  BratConfig c;
  try {
    c = default_brat_config();
  } catch (const ConfigError& e) {
    failure = std::string("default config does not parse: ") + e.what();
    return false;
  }
  if (c.joints.size() != static_cast<size_t>(kBratJointCount) || c.joints[5].channel != 0) {
    failure = "default config: expected six joints with the right ankle on channel 0";
    return false;
  }
  try {
    (void)parse_brat_config(R"({"ssc32":{"port":"x","baud":1},"i2c":{},"joints":[]})");
    failure = "a config with ssc32.baud 1 was accepted";
    return false;
  } catch (const ConfigError&) {
  }
  return true;
}

bool check_mapping(std::string& failure) {
  JointConfig j;
  j.direction = -1;
  j.offset_us = 30;
  for (int logical = 900; logical <= 2100; logical += 50) {
    const int pulse = logical_to_pulse(j, logical);
    if (pulse_to_logical(j, pulse) != logical) {
      failure = "mapping does not round-trip at logical " + std::to_string(logical) + " us";
      return false;
    }
  }
  if (logical_to_pulse(j, 1600) != 1430) {
    failure = "mapping: direction -1 offset 30 should put logical 1600 at pulse 1430";
    return false;
  }
  return true;
}

bool check_driver(std::string& failure) {
  ScriptedLink link;
  Ssc32Driver driver(link);
  if (driver.move({{16, 1600}, {0, 1400}}, 250) != Ssc32Status::Ok ||
      link.lines().empty() || link.lines().back() != "#16P1600#0P1400T250\r") {
    failure = "ssc32: the group move was not formatted as #16P1600#0P1400T250";
    return false;
  }
  link.script("+");
  bool moving = false;
  if (driver.busy(moving) != Ssc32Status::Ok || !moving || link.lines().back() != "Q\r") {
    failure = "ssc32: Q answering '+' did not parse as moving";
    return false;
  }
  link.script(std::string{static_cast<char>(150), static_cast<char>(210)});
  std::vector<int> pulses;
  if (driver.read_pulses({16, 0}, pulses) != Ssc32Status::Ok || pulses != std::vector<int>{1500, 2100} ||
      link.lines().back() != "QP 16 QP 0\r") {
    failure = "ssc32: QP 16 QP 0 answering 150,210 did not parse as 1500,2100 us";
    return false;
  }
  link.script("*");
  if (driver.busy(moving) != Ssc32Status::Malformed) {
    failure = "ssc32: a Q reply of '*' was not rejected";
    return false;
  }
  return true;
}

bool check_handshake(std::string& failure) {
  const BratConfig config = default_brat_config();
  FakeSsc32 controller;
  ScriptedLink link([&controller](const std::string& line) { return controller(line); });
  Ssc32Driver driver(link);
  FakeI2cBus bus;
  bus.regs[mpu6050::kRegAccelXoutH + 4] = 0x40;  // ACCEL_ZOUT = 0x4000 = 16384 LSB = 1 g
  Mpu6050 imu(bus);
  if (imu.init() != Mpu6050Status::Ok) {
    failure = "mpu6050: start-up against the fake sensor failed";
    return false;
  }
  BratHal hal(config, driver, &imu);
  node::Node node(hal, brat_board_info(config));

  proto::FrameWriter host_tx;
  proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, 0xB4A7u, 0, {}};
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = host_tx.write(hello, buf, sizeof buf);
  hal.push_from_host(buf, n);
  node.poll();
  hal.service(node);

  proto::FrameReceiver host_rx;
  bool got_caps = false;
  proto::Capabilities caps{};
  while (hal.pending_for_host() > 0) {
    uint8_t b = 0;
    (void)hal.take_for_host(&b, 1);
    if (host_rx.push(b) && proto::decode_frame(host_rx.frame(), caps)) got_caps = true;
  }
  if (!got_caps) {
    failure = "node: no CAPABILITIES after HELLO";
    return false;
  }
  if (caps.nonce_echo != hello.nonce || caps.robot != proto::RobotKind::Brat ||
      caps.joint_count != kBratJointCount || caps.joints[0].kind != proto::JointKind::ServoMicros ||
      caps.sensor != proto::SensorKind::Mpu6050 || caps.accel_lsb_per_g != mpu6050::kLsbPerG) {
    failure = "node: CAPABILITIES do not describe the BRAT (robot, joints, sensor, nonce)";
    return false;
  }
  if (node.state() != proto::NodeState::Ready) {
    failure = std::string("node: state after the handshake is ") + proto::node_state_name(node.state());
    return false;
  }
  int16_t accel[3] = {};
  if (!hal.accel_read(accel) || accel[2] != 16384) {
    failure = "mpu6050: the burst did not read 16384 LSB on +Z";
    return false;
  }
  return true;
}

// The HELLO auth on this CPU (the Pi's ARM, or qemu-arm) against a vector computed with Python's
// hmac module: a wrong shift or word size would lock every host out.
bool check_auth(std::string& failure) {
  const uint8_t secret[] = {'b', 'r', 'a', 't', ' ', 's', 'e', 'c', 'r', 'e', 't'};
  const uint8_t want[proto::kHelloAuthSize] = {0xce, 0xb7, 0x05, 0x9c, 0x25, 0xa1, 0x6c, 0xef};
  uint8_t got[proto::kHelloAuthSize];
  hello_auth(secret, sizeof secret, 0x12345678u, 99u, got);
  for (uint8_t i = 0; i < proto::kHelloAuthSize; ++i) {
    if (got[i] != want[i]) {
      failure = "hello_auth: HMAC-SHA256 of challenge 0x12345678 and nonce 99 differs from the reference";
      return false;
    }
  }
  return true;
}

}  // namespace

bool run_self_test(std::string& failure) {
  return check_config(failure) && check_mapping(failure) && check_driver(failure) &&
         check_handshake(failure) && check_auth(failure);
}

}  // namespace gaitlab::pi
