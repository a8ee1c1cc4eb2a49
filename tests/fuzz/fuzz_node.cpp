// The node core (firmware/core) on tests/node's FakeHal, driven by a script read from the input:
// raw bytes, well-formed frames of any type with any payload, HELLOs and JOINT_COMMANDs built from
// input fields, CONFIG_SETs, board faults, and a fake clock that input bytes move forward. After
// every poll the board's safety properties must hold, whatever came before:
//   - a host silent for the configured watchdog (itself within 50..300 ms) finds no session and
//     no joint moving;
//   - joints move only in Executing, Executing only inside a session a HELLO opened, and never
//     while an ESTOP is latched;
//   - everything the node writes is a well-formed frame of a type a node sends.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "firmware/core/node.hpp"
#include "tests/fuzz/fuzz_check.hpp"
#include "tests/node/fake_hal.hpp"
#include "tests/protocol/helpers.hpp"

namespace {

namespace proto = gaitlab::proto;
namespace node = gaitlab::node;
using gaitlab::fuzz::Cursor;
using proto::MsgType;
using proto::NodeState;

// The board from the first script byte: 0..8 joints, steppers or servos, with or without a sensor.
node::BoardInfo board_from(uint8_t b) {
  node::BoardInfo info{};
  const bool servos = (b & 0x10) != 0;
  info.robot = servos ? proto::RobotKind::Brat : proto::RobotKind::Mega;
  info.sensor = (b & 0x20) != 0 ? proto::SensorKind::None
                                : (servos ? proto::SensorKind::Mpu6050 : proto::SensorKind::Adxl345);
  info.accel_lsb_per_g = 256;
  info.up_axis = static_cast<uint8_t>((b >> 6) % 3);
  info.up_sign = (b & 0x80) != 0 ? -1 : 1;
  info.joint_count = static_cast<uint8_t>((b & 0x0F) % (proto::kMaxJoints + 1));
  for (uint8_t i = 0; i < proto::kMaxJoints; ++i) {
    info.joints[i] = servos ? proto::JointSpec{proto::JointKind::ServoMicros, 500, 2500}
                            : proto::JointSpec{proto::JointKind::StepperSteps, -1024, 1024};
  }
  return info;
}

class Harness {
 public:
  Harness(const node::BoardInfo& info, const node::NodeConfig& config, uint32_t start_us)
      : hal_(start_us), node_(hal_, info, config), last_bytes_us_(start_us) {}

  void run(Cursor& in) {
    poll();
    while (!in.done()) step(in);
  }

 private:
  void step(Cursor& in) {
    switch (in.u8() % 9) {
      case 0: {  // raw bytes, as the line delivers them
        uint8_t buf[255];
        deliver(buf, in.bytes(buf, in.u8()));
        break;
      }
      case 1:  // a short wait: the loop polls again after 0..255 ms
        hal_.advance_ms(in.u8());
        poll();
        break;
      case 2: {  // a silence of up to 6.4 s (past the longest watchdog there is), polled 8 times
        const uint32_t step_ms = in.u8() * 25u / 8u;
        for (int i = 0; i < 8; ++i) {
          hal_.advance_ms(step_ms);
          poll();
        }
        break;
      }
      case 3: {  // a HELLO the node accepts unless the flags or auth say otherwise
        proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, in.u32(), in.u8(), {}};
        if ((hello.flags & 0x80) != 0) in.bytes(hello.auth, sizeof hello.auth);
        send(hello);
        break;
      }
      case 4: {  // a JOINT_COMMAND
        proto::JointCommand cmd{};
        cmd.mode = static_cast<proto::CommandMode>(in.u8() % 3);
        cmd.duration_ms = in.u16();
        cmd.count = static_cast<uint8_t>(in.u8() % (proto::kMaxJoints + 1));
        for (uint8_t i = 0; i < cmd.count; ++i) cmd.targets[i] = static_cast<int16_t>(in.u16());
        send(cmd);
        break;
      }
      case 5: {  // any type, any version and flags, any payload, with a CRC that passes
        const uint8_t version = in.u8();
        const uint8_t type = in.u8();
        const uint8_t flags = in.u8();
        uint8_t payload[proto::kMaxPayload];
        const size_t len = in.bytes(payload, in.u8() % (proto::kMaxPayload + 1));
        send_raw(version, type, flags, payload, len);
        break;
      }
      case 6:  // a CONFIG_SET, known keys and unknown ones
        send(proto::ConfigSet{static_cast<proto::ConfigKey>(in.u8() % 6),
                              static_cast<int32_t>(in.u32())});
        break;
      case 7:  // the board changes under the node
        hal_.accel_ok = (in.u8() & 1) != 0;
        hal_.accel = {static_cast<int16_t>(in.u16()), static_cast<int16_t>(in.u16()),
                      static_cast<int16_t>(in.u16())};
        hal_.accept_config = (in.u8() & 1) != 0;
        hal_.overruns = in.u16();
        break;
      case 8:  // a fault the board reports (a sensor, a servo controller, an overrun)
        node_.raise_fault(static_cast<proto::FaultCode>(1 + in.u8() % 8), in.u16());
        check();
        break;
    }
  }

  template <typename T>
  void send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = writer_.write(msg, buf, sizeof buf);
    GAITLAB_FUZZ_CHECK(n != 0);
    deliver(buf, n);
  }

  void send_raw(uint8_t version, uint8_t type, uint8_t flags, const uint8_t* payload, size_t len) {
    proto::test::Bytes raw{version, type, writer_.next_seq(), flags, static_cast<uint8_t>(len)};
    raw.insert(raw.end(), payload, payload + len);
    const uint16_t crc = proto::frame_crc(raw.data(), raw.size(), static_cast<MsgType>(type));
    raw.push_back(static_cast<uint8_t>(crc));
    raw.push_back(static_cast<uint8_t>(crc >> 8));
    const proto::test::Bytes wire = proto::test::stuff(raw);
    deliver(wire.data(), wire.size());
  }

  void deliver(const uint8_t* bytes, size_t n) {
    if (n == 0) return;
    hal_.to_node.insert(hal_.to_node.end(), bytes, bytes + n);
    last_bytes_us_ = hal_.micros();
    do {
      poll();
    } while (!hal_.to_node.empty());
  }

  void poll() {
    const size_t waiting = hal_.to_node.size();
    const bool input_left = node_.poll();
    // A poll takes a bounded number of bytes (a flood must not starve the board's main loop) and
    // says when it left some.
    GAITLAB_FUZZ_CHECK(waiting - hal_.to_node.size() <= node::kRxBytesPerPoll);
    GAITLAB_FUZZ_CHECK(input_left || hal_.to_node.empty());
    check();
  }

  void check() {
    for (size_t i = seen_events_; i < hal_.events.size(); ++i) {
      switch (hal_.events[i].first) {
        case node::Event::SessionStarted: session_open_ = true; break;
        case node::Event::SessionRefused: session_open_ = false; break;
        case node::Event::LinkTimeout:
          // The watchdog's own stop, not just a state change.
          GAITLAB_FUZZ_CHECK(hal_.stop_calls > stops_seen_);
          session_open_ = false;
          break;
        default: break;
      }
    }
    seen_events_ = hal_.events.size();
    stops_seen_ = hal_.stop_calls;

    const NodeState state = node_.state();
    const uint32_t timeout_ms = node_.config().heartbeat_timeout_ms;
    GAITLAB_FUZZ_CHECK(timeout_ms >= node::kMinHeartbeatTimeoutMs &&
                       timeout_ms <= node::kMaxHeartbeatTimeoutMs);
    const uint32_t silent_us = hal_.micros() - last_bytes_us_;
    if (silent_us >= timeout_ms * 1000u) {
      GAITLAB_FUZZ_CHECK(state == NodeState::NoSession);
      GAITLAB_FUZZ_CHECK(!hal_.joints_busy());
    }
    if (state != NodeState::Executing) GAITLAB_FUZZ_CHECK(!hal_.joints_busy());
    if (state == NodeState::Executing) GAITLAB_FUZZ_CHECK(session_open_);
    if (node_.estop_latched()) {
      GAITLAB_FUZZ_CHECK(state != NodeState::Ready && state != NodeState::Executing);
    }

    for (uint8_t b : hal_.from_node) {
      if (!from_node_.push(b)) continue;
      check_sent(from_node_.frame());
    }
    hal_.from_node.clear();
    GAITLAB_FUZZ_CHECK(from_node_.counters().bad_frames() == 0);
    GAITLAB_FUZZ_CHECK(node_.tx_short_writes() == 0);
  }

  static void check_sent(const proto::Frame& f) {
    GAITLAB_FUZZ_CHECK(f.header.version == proto::kProtocolVersion);
    switch (f.header.type) {
      case MsgType::Capabilities: must_decode<proto::Capabilities>(f); break;
      case MsgType::Heartbeat: must_decode<proto::Heartbeat>(f); break;
      case MsgType::SensorSample: must_decode<proto::SensorSample>(f); break;
      case MsgType::Ack: must_decode<proto::Ack>(f); break;
      case MsgType::Nack: must_decode<proto::Nack>(f); break;
      case MsgType::Fault: must_decode<proto::Fault>(f); break;
      case MsgType::ConfigValue: must_decode<proto::ConfigValue>(f); break;
      default: gaitlab::fuzz::fail("the node sent a host's message type", __FILE__, __LINE__);
    }
  }

  template <typename T>
  static void must_decode(const proto::Frame& f) {
    T msg{};
    GAITLAB_FUZZ_CHECK(proto::decode_frame(f, msg));
  }

  node::test::FakeHal hal_;
  node::Node node_;
  proto::FrameWriter writer_;
  proto::FrameReceiver from_node_;
  uint32_t last_bytes_us_;
  size_t seen_events_ = 0;
  int stops_seen_ = 0;
  bool session_open_ = false;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Cursor in(data, size);
  const node::BoardInfo info = board_from(in.u8());
  node::NodeConfig config;
  config.tilt_limit_deg = static_cast<uint8_t>(in.u8() % (node::kMaxTiltLimitDeg + 1));
  // The clock starts anywhere up to 16.7 s short of its 2^32 wrap.
  const uint32_t start_us = static_cast<uint32_t>(in.u8()) << 24;
  Harness harness(info, config, start_us);
  harness.run(in);
  return 0;
}
