#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "common/frame.hpp"
#include "firmware/core/node.hpp"
#include "firmware/pi/brat_hal.hpp"
#include "firmware/pi/fakes/fake_i2c_bus.hpp"
#include "firmware/pi/fakes/fake_ssc32.hpp"
#include "firmware/pi/fakes/scripted_link.hpp"

using namespace gaitlab;
using namespace gaitlab::pi;

namespace {

// The robot side (FakeSsc32 behind a ScriptedLink, fake MPU6050, fake clock) and the host side
// (frames in and out of the HAL's byte queues) around one BratHal + Node.
struct Rig {
  BratConfig config = default_brat_config();
  FakeSsc32 controller;
  bool controller_silent = false;
  ScriptedLink link{[this](const std::string& line) {
    return controller_silent ? std::string() : controller(line);
  }};
  Ssc32Driver driver{link, std::chrono::milliseconds(5)};
  FakeI2cBus bus;
  Mpu6050 imu{bus};
  uint64_t now_us = 1000;
  BratHal hal{config, driver, &imu, [this] { return now_us; }};
  node::Node node{hal, brat_board_info(config)};
  proto::FrameWriter host_tx;
  proto::FrameReceiver host_rx;
  std::vector<proto::Frame> frames;

  template <typename T>
  void send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = host_tx.write(msg, buf, sizeof buf);
    REQUIRE(n > 0);
    hal.push_from_host(buf, n);
  }
  void poll() {
    node.poll();
    hal.service(node);
    uint8_t b = 0;
    while (hal.take_for_host(&b, 1) == 1) {
      if (host_rx.push(b)) frames.push_back(host_rx.frame());
    }
  }
  template <typename T>
  std::vector<T> take() {
    std::vector<T> out;
    std::vector<proto::Frame> rest;
    for (const proto::Frame& f : frames) {
      T msg{};
      if (proto::decode_frame(f, msg)) {
        out.push_back(msg);
      } else {
        rest.push_back(f);
      }
    }
    frames = rest;
    return out;
  }
  proto::Capabilities handshake() {
    send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 0x1234u, 0, {}});
    poll();
    const auto caps = take<proto::Capabilities>();
    REQUIRE(caps.size() == 1);
    return caps[0];
  }
  void command(std::initializer_list<int16_t> targets, uint16_t duration_ms) {
    proto::JointCommand cmd{};
    cmd.mode = proto::CommandMode::AbsoluteMicros;
    cmd.duration_ms = duration_ms;
    cmd.count = static_cast<uint8_t>(targets.size());
    size_t i = 0;
    for (int16_t t : targets) cmd.targets[i++] = t;
    send(cmd);
    poll();
  }
  // Advances the fake clock in 1 ms ticks, polling, until a SENSOR_SAMPLE arrives (or 2 s pass).
  std::vector<proto::SensorSample> run_until_sample() {
    for (int ms = 0; ms < 2000; ++ms) {
      send(proto::Heartbeat{});
      now_us += 1000;
      poll();
      auto samples = take<proto::SensorSample>();
      if (!samples.empty()) return samples;
    }
    return {};
  }
  bool any_line_contains(const std::string& needle) const {
    for (const std::string& l : link.lines()) {
      if (l.find(needle) != std::string::npos) return true;
    }
    return false;
  }
};

}  // namespace

TEST_CASE("brat board info reports six servo joints with the config's limits", "[pi][hal]") {
  BratConfig c = default_brat_config();
  c.joints[2].min_us = 1000;
  c.joints[2].max_us = 1900;
  const node::BoardInfo info = brat_board_info(c);
  CHECK(info.robot == proto::RobotKind::Brat);
  CHECK(info.sensor == proto::SensorKind::Mpu6050);
  CHECK(info.accel_lsb_per_g == 16384);
  CHECK(info.up_axis == 2);
  CHECK(info.up_sign == 1);
  REQUIRE(info.joint_count == 6);
  for (int i = 0; i < 6; ++i) CHECK(info.joints[i].kind == proto::JointKind::ServoMicros);
  CHECK(info.joints[2].min == 1000);
  CHECK(info.joints[2].max == 1900);
  CHECK(info.joints[0].max == 2100);
}

TEST_CASE("HELLO through BratHal gets the BRAT's CAPABILITIES", "[pi][hal]") {
  Rig rig;
  const proto::Capabilities caps = rig.handshake();
  CHECK(caps.nonce_echo == 0x1234u);
  CHECK(caps.robot == proto::RobotKind::Brat);
  CHECK(caps.joint_count == 6);
  CHECK(caps.joints[5].kind == proto::JointKind::ServoMicros);
  CHECK(caps.joints[5].min == 900);
  CHECK(rig.node.state() == proto::NodeState::Ready);
  CHECK(rig.take<proto::Fault>().empty());
}

TEST_CASE("an AbsoluteMicros command reaches the SSC-32 as one mapped group move", "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.link.clear_lines();
  rig.command({1600, 1500, 1450, 1400, 1700, 1500}, 200);
  REQUIRE(rig.node.state() == proto::NodeState::Executing);
  // Right leg mirrored (direction -1): logical 1400 -> 1600, 1700 -> 1300.
  CHECK(rig.any_line_contains("#16P1600#17P1500#18P1450#2P1600#1P1300#0P1500T200\r"));
  CHECK(rig.controller.pulse(2) == 1600);

  rig.bus.regs[mpu6050::kRegAccelXoutH + 4] = 0x40;  // +Z reads 1 g
  const auto samples = rig.run_until_sample();
  REQUIRE(samples.size() == 1);
  const proto::SensorSample& s = samples[0];
  CHECK(rig.now_us >= 1000 + 200 * 1000);  // not before the command's duration
  const int16_t expected[6] = {1600, 1500, 1450, 1400, 1700, 1500};
  for (int i = 0; i < 6; ++i) CHECK(s.positions[i] == expected[i]);
  CHECK(s.accel_raw[2] == 16384);
  CHECK((s.flags & proto::kSampleMoved) != 0);
  CHECK(rig.node.state() == proto::NodeState::Ready);
}

TEST_CASE("targets beyond the soft limits are clamped before they are mapped", "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.command({2400, 1500, 1500, 600, 1500, 1500}, 0);
  CHECK(rig.any_line_contains("#16P2100#17P1500#18P1500#2P2100#1P1500#0P1500T0\r"));
}

TEST_CASE("busy polling with Q is rate-limited", "[pi][hal]") {
  Rig rig;
  const std::vector<int16_t> targets(6, 1500);
  rig.hal.joints_move(targets.data(), 6, 100);
  rig.controller.set_busy_polls(1);
  rig.link.clear_lines();
  for (int i = 0; i < 10; ++i) CHECK(rig.hal.joints_busy());
  CHECK(rig.link.lines().empty());
  rig.now_us += BratHal::kBusyPollIntervalUs;
  CHECK(rig.hal.joints_busy());  // '+'
  rig.now_us += BratHal::kBusyPollIntervalUs;
  CHECK_FALSE(rig.hal.joints_busy());  // '.'
  CHECK(rig.link.lines() == std::vector<std::string>{"Q\r", "Q\r"});
}

TEST_CASE("joints_stop holds the read-back pose and never goes limp", "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.command({1600, 1550, 1500, 1400, 1500, 1500}, 0);
  // The servos are somewhere on the way (the controller interpolates): hold reads where they are.
  rig.controller.set_pulse(16, 1580);
  rig.link.clear_lines();
  rig.hal.joints_stop();
  REQUIRE(rig.link.lines().size() == 2);
  CHECK(rig.link.lines()[0] == "QP 16 QP 17 QP 18 QP 2 QP 1 QP 0\r");
  CHECK(rig.link.lines()[1] == "#16P1580#17P1550#18P1500#2P1600#1P1500#0P1500T0\r");
  CHECK(rig.controller.pulse(16) == 1580);
}

TEST_CASE("a link timeout holds the pose, the servos stay stiff", "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.command({1600, 1500, 1500, 1500, 1500, 1500}, 0);
  (void)rig.run_until_sample();
  rig.link.clear_lines();
  for (int ms = 0; ms < 400 && rig.node.state() != proto::NodeState::NoSession; ++ms) {
    rig.now_us += 1000;
    rig.poll();
  }
  REQUIRE(rig.node.state() == proto::NodeState::NoSession);
  const auto faults = rig.take<proto::Fault>();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].code == proto::FaultCode::LinkTimeout);
  CHECK(rig.any_line_contains("#16P1600#17P1500#18P1500#2P1500#1P1500#0P1500T0\r"));
  for (const std::string& l : rig.link.lines()) CHECK(l.find("P0#") == std::string::npos);
  CHECK(rig.controller.pulse(16) == 1600);
}

TEST_CASE("a silent SSC-32 raises FAULT ControllerSilent once, never a hang", "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.controller_silent = true;
  rig.command({1600, 1500, 1500, 1500, 1500, 1500}, 0);
  for (int ms = 0; ms < 50 && rig.node.state() != proto::NodeState::Faulted; ++ms) {
    rig.send(proto::Heartbeat{});
    rig.now_us += 1000;
    rig.poll();
  }
  CHECK(rig.node.state() == proto::NodeState::Faulted);
  CHECK_FALSE(rig.hal.controller_ok());
  // Keep polling: the controller is still dead, but the host hears about it once.
  for (int ms = 0; ms < 20; ++ms) {
    rig.send(proto::Heartbeat{});
    rig.now_us += 1000;
    rig.poll();
  }
  const auto faults = rig.take<proto::Fault>();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].code == proto::FaultCode::ControllerSilent);
  const auto nacks = rig.take<proto::Nack>();
  REQUIRE(nacks.size() == 1);
  CHECK(nacks[0].status == proto::Status::Faulted);
}

TEST_CASE("a command after the host clears a controller fault is answered even while the SSC-32 stays broken",
          "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.controller_silent = true;
  auto run_until_not_executing = [&rig] {
    for (int ms = 0; ms < 100 && rig.node.state() == proto::NodeState::Executing; ++ms) {
      rig.send(proto::Heartbeat{});
      rig.now_us += 1000;
      rig.poll();
    }
  };
  rig.command({1600, 1500, 1500, 1500, 1500, 1500}, 0);
  run_until_not_executing();
  REQUIRE(rig.node.state() == proto::NodeState::Faulted);
  REQUIRE(rig.take<proto::Fault>().size() == 1);
  REQUIRE(rig.take<proto::Nack>().size() == 1);

  // Still broken: the next command must end in a NACK, not stay "executing" for ever.
  rig.send(proto::ClearEstop{});
  rig.poll();
  REQUIRE(rig.node.state() == proto::NodeState::Ready);
  rig.command({1500, 1500, 1500, 1500, 1500, 1500}, 0);
  run_until_not_executing();
  CHECK(rig.node.state() == proto::NodeState::Faulted);
  const auto faults = rig.take<proto::Fault>();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].code == proto::FaultCode::ControllerSilent);
  const auto nacks = rig.take<proto::Nack>();
  REQUIRE(nacks.size() == 1);
  CHECK(nacks[0].status == proto::Status::Faulted);

  // Answering again: cleared once more, a command completes with its sample.
  rig.controller_silent = false;
  rig.send(proto::ClearEstop{});
  rig.poll();
  rig.command({1550, 1500, 1500, 1500, 1500, 1500}, 0);
  CHECK(rig.run_until_sample().size() == 1);
  CHECK(rig.hal.controller_ok());
  CHECK(rig.take<proto::Fault>().empty());
}

TEST_CASE("every command of an e-stopped node that reads a broken SSC-32 is followed by FAULT ControllerSilent",
          "[pi][hal]") {
  Rig rig;
  rig.handshake();
  rig.command({1600, 1500, 1500, 1500, 1500, 1500}, 0);
  REQUIRE(rig.run_until_sample().size() == 1);
  rig.send(proto::Estop{0});
  rig.poll();
  REQUIRE(rig.node.state() == proto::NodeState::Estopped);
  (void)rig.take<proto::Ack>();
  for (int round = 0; round < 2; ++round) {
    INFO("command " << round);
    rig.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 1u, 0, {}});  // a new host, still e-stopped
    rig.poll();
    REQUIRE(rig.node.state() == proto::NodeState::Estopped);
    REQUIRE(rig.take<proto::Fault>().empty());
    rig.controller_silent = true;  // from the first command on (the second HELLO's hold finds it broken too)
    rig.command({1500, 1500, 1500, 1500, 1500, 1500}, 0);
    const auto samples = rig.take<proto::SensorSample>();
    REQUIRE(samples.size() == 1);
    CHECK((samples[0].flags & proto::kSampleEstopped) != 0);
    CHECK(samples[0].positions[0] == 1600);  // the last pose read, not garbage
    const auto faults = rig.take<proto::Fault>();
    REQUIRE(faults.size() == 1);
    CHECK(faults[0].code == proto::FaultCode::ControllerSilent);
    CHECK(faults[0].detail == static_cast<uint16_t>(Ssc32Status::Timeout));
  }
}

TEST_CASE("a missing MPU6050 is FAULT SensorMissing at session start", "[pi][hal]") {
  Rig rig;
  rig.bus.nack = true;
  rig.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 7u, 0, {}});
  rig.poll();
  CHECK(rig.take<proto::Capabilities>().size() == 1);
  const auto faults = rig.take<proto::Fault>();
  REQUIRE(faults.size() == 1);
  CHECK(faults[0].code == proto::FaultCode::SensorMissing);
  CHECK(rig.node.state() == proto::NodeState::Faulted);
  int16_t raw[3];
  CHECK_FALSE(rig.hal.accel_read(raw));
}

TEST_CASE("events become one readable log line each", "[pi][hal]") {
  Rig rig;
  std::vector<std::string> log;
  rig.hal.set_log_sink([&](const std::string& l) { log.push_back(l); });
  rig.handshake();
  REQUIRE(log.size() == 1);
  CHECK(log[0] == "session started");
  CHECK(describe_event(node::Event::LinkTimeout, 251).find("251 ms") != std::string::npos);
  CHECK(describe_event(node::Event::Fault, 6) == "fault: " + std::string(proto::fault_name(proto::FaultCode::ControllerSilent)));
}
