#pragma once
// The messages behind docs/protocol.md's hex examples, declared once so that the test which checks
// the document and the program which prints the blocks (protocol_examples) cannot disagree. Values
// are chosen to exercise the encoding: negative int16s, 0x00 bytes inside fields, full joint arrays.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/frame.hpp"

namespace gaitlab::proto::examples {

struct Example {
  std::string name;  // the block's example=NAME
  MsgType type;
  uint8_t seq;
  // Encodes the example into a complete wire frame (stuffed, delimiter included).
  std::function<std::vector<uint8_t>()> encode;
};

template <typename T>
Example make_example(std::string name, uint8_t seq, T msg) {
  return Example{std::move(name), MessageType<T>::value, seq, [msg, seq] {
                   std::vector<uint8_t> out(kMaxWireFrame);
                   const size_t n = encode_frame(msg, seq, out.data(), out.size());
                   out.resize(n);
                   return out;
                 }};
}

inline constexpr uint32_t kExampleNonce = 0x12005634;
inline constexpr uint32_t kForeignSchema = 0xDEADBEEF;

inline Capabilities mega_capabilities() {
  Capabilities m{};
  m.protocol_version = kProtocolVersion;
  m.schema_hash = kSchemaHash;
  m.robot = RobotKind::Mega;
  m.fw_major = 0;
  m.fw_minor = 1;
  m.fw_patch = 0;
  m.reset_cause = 0x02;  // MCUSR.EXTRF: the reset line, pulled by DTR when the port opened
  m.sensor = SensorKind::Adxl345;
  m.accel_lsb_per_g = 256;
  m.heartbeat_timeout_ms = 250;
  m.nonce_echo = kExampleNonce;
  m.joint_count = 6;
  const int16_t limits[6][2] = {{-512, 512}, {-1024, 0}, {-400, 400},
                                {-512, 512}, {-1024, 0}, {-400, 400}};
  for (int i = 0; i < 6; ++i) m.joints[i] = {JointKind::StepperSteps, limits[i][0], limits[i][1]};
  return m;
}

inline std::vector<Example> all() {
  std::vector<Example> v;
  v.push_back(make_example("hello", 0, Hello{kProtocolVersion, kSchemaHash, kExampleNonce, 0, {}}));
  v.push_back(make_example("capabilities", 0, mega_capabilities()));
  v.push_back(make_example("heartbeat", 1,
                           Heartbeat{NodeState::Ready, FaultCode::None, 3, 0, 123456, 0}));
  v.push_back(make_example("joint_command", 1,
                           JointCommand{CommandMode::RelativeSteps, 0, 6, {10, 0, 0, -10, 0, 0}}));
  v.push_back(make_example(
      "joint_command_servo", 2,
      JointCommand{CommandMode::AbsoluteMicros, 200, 6, {1500, 1620, 1380, 1500, 900, 2100}}));
  v.push_back(make_example("sensor_sample", 2,
                           SensorSample{42, 3000000, {-12, 5, 251}, 256, 1, kSampleMoved, 6,
                                        {10, 0, 0, -10, 0, 0}}));
  v.push_back(make_example("ack", 3, Ack{7, MsgType::ClearEstop, Status::Ok}));
  v.push_back(make_example("nack", 0,
                           Nack{0, MsgType::Hello, Status::SchemaMismatch, kProtocolVersion,
                                kProtocolVersion, kSchemaHash, kForeignSchema, 0, 0}));
  v.push_back(make_example("nack_busy", 4,
                           Nack{5, MsgType::JointCommand, Status::Busy, 0, 0, 0, 0, 0, 0}));
  v.push_back(make_example("estop", 6, Estop{1}));
  v.push_back(make_example("clear_estop", 7, ClearEstop{}));
  v.push_back(make_example("fault", 5, Fault{FaultCode::LinkTimeout, 260}));
  v.push_back(make_example("config_set", 8, ConfigSet{ConfigKey::HeartbeatTimeoutMs, 200}));
  v.push_back(make_example("config_get", 9, ConfigGet{ConfigKey::StepRateHz}));
  v.push_back(make_example("config_value", 6, ConfigValue{ConfigKey::StepRateHz, Status::Ok, 500}));
  return v;
}

}  // namespace gaitlab::proto::examples
