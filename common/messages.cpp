#include "common/messages.hpp"

namespace gaitlab {
namespace proto {

namespace {

bool valid_state(uint8_t v) { return v <= static_cast<uint8_t>(NodeState::Faulted); }
bool valid_fault(uint8_t v) { return v <= static_cast<uint8_t>(FaultCode::Estop); }
bool valid_status(uint8_t v) { return v <= static_cast<uint8_t>(Status::Unauthorized); }
bool valid_mode(uint8_t v) { return v <= static_cast<uint8_t>(CommandMode::AbsoluteMicros); }
bool valid_robot(uint8_t v) { return v <= static_cast<uint8_t>(RobotKind::Brat); }
bool valid_sensor(uint8_t v) { return v <= static_cast<uint8_t>(SensorKind::Mpu6050); }
bool valid_joint_kind(uint8_t v) {
  return v == static_cast<uint8_t>(JointKind::StepperSteps) ||
         v == static_cast<uint8_t>(JointKind::ServoMicros);
}
bool valid_key(uint8_t v) {
  return v >= static_cast<uint8_t>(ConfigKey::HeartbeatTimeoutMs) &&
         v <= static_cast<uint8_t>(ConfigKey::TiltLimitDeg);
}

}  // namespace

const char* msg_type_name(MsgType type) {
  switch (type) {
    case MsgType::Hello: return "HELLO";
    case MsgType::Capabilities: return "CAPABILITIES";
    case MsgType::Heartbeat: return "HEARTBEAT";
    case MsgType::JointCommand: return "JOINT_COMMAND";
    case MsgType::SensorSample: return "SENSOR_SAMPLE";
    case MsgType::Ack: return "ACK";
    case MsgType::Nack: return "NACK";
    case MsgType::Estop: return "ESTOP";
    case MsgType::ClearEstop: return "CLEAR_ESTOP";
    case MsgType::Fault: return "FAULT";
    case MsgType::ConfigSet: return "CONFIG_SET";
    case MsgType::ConfigGet: return "CONFIG_GET";
    case MsgType::ConfigValue: return "CONFIG_VALUE";
  }
  return "UNKNOWN";
}

const char* status_name(Status status) {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::VersionMismatch: return "version_mismatch";
    case Status::SchemaMismatch: return "schema_mismatch";
    case Status::NoSession: return "no_session";
    case Status::BadMode: return "bad_mode";
    case Status::BadJointCount: return "bad_joint_count";
    case Status::Estopped: return "estopped";
    case Status::Clamped: return "clamped";
    case Status::UnknownKey: return "unknown_key";
    case Status::BadValue: return "bad_value";
    case Status::Busy: return "busy";
    case Status::BadPayload: return "bad_payload";
    case Status::UnknownType: return "unknown_type";
    case Status::Faulted: return "faulted";
    case Status::InUse: return "in_use";
    case Status::Unauthorized: return "unauthorized";
  }
  return "unknown";
}

const char* fault_name(FaultCode code) {
  switch (code) {
    case FaultCode::None: return "none";
    case FaultCode::LinkTimeout: return "link_timeout";
    case FaultCode::SensorMissing: return "sensor_missing";
    case FaultCode::SensorRead: return "sensor_read";
    case FaultCode::JointLimit: return "joint_limit";
    case FaultCode::Tilt: return "tilt";
    case FaultCode::ControllerSilent: return "controller_silent";
    case FaultCode::RxOverrun: return "rx_overrun";
    case FaultCode::Estop: return "estop";
  }
  return "unknown";
}

const char* node_state_name(NodeState state) {
  switch (state) {
    case NodeState::NoSession: return "no_session";
    case NodeState::Ready: return "ready";
    case NodeState::Executing: return "executing";
    case NodeState::Estopped: return "estopped";
    case NodeState::Faulted: return "faulted";
  }
  return "unknown";
}

const char* robot_kind_name(RobotKind kind) {
  switch (kind) {
    case RobotKind::Unknown: return "unknown";
    case RobotKind::Mega: return "mega";
    case RobotKind::Brat: return "brat";
  }
  return "unknown";
}

void encode_payload(const Hello& m, Writer& w) {
  w.u8(m.protocol_version);
  w.u32(m.schema_hash);
  w.u32(m.nonce);
  w.u8(m.flags);
  for (uint8_t i = 0; i < kHelloAuthSize; ++i) w.u8(m.auth[i]);
}

bool decode_payload(Reader& r, Hello& m) {
  m.protocol_version = r.u8();
  m.schema_hash = r.u32();
  m.nonce = r.u32();
  m.flags = r.u8();
  for (uint8_t i = 0; i < kHelloAuthSize; ++i) m.auth[i] = r.u8();
  return r.ok();
}

void encode_payload(const Capabilities& m, Writer& w) {
  w.u8(m.protocol_version);
  w.u32(m.schema_hash);
  w.u8(static_cast<uint8_t>(m.robot));
  w.u8(m.fw_major);
  w.u8(m.fw_minor);
  w.u8(m.fw_patch);
  w.u8(m.reset_cause);
  w.u8(static_cast<uint8_t>(m.sensor));
  w.u16(m.accel_lsb_per_g);
  w.u16(m.heartbeat_timeout_ms);
  w.u32(m.nonce_echo);
  const uint8_t n = m.joint_count <= kMaxJoints ? m.joint_count : kMaxJoints;
  w.u8(n);
  for (uint8_t i = 0; i < n; ++i) {
    w.u8(static_cast<uint8_t>(m.joints[i].kind));
    w.i16(m.joints[i].min);
    w.i16(m.joints[i].max);
  }
}

bool decode_payload(Reader& r, Capabilities& m) {
  m.protocol_version = r.u8();
  m.schema_hash = r.u32();
  const uint8_t robot = r.u8();
  m.fw_major = r.u8();
  m.fw_minor = r.u8();
  m.fw_patch = r.u8();
  m.reset_cause = r.u8();
  const uint8_t sensor = r.u8();
  m.accel_lsb_per_g = r.u16();
  m.heartbeat_timeout_ms = r.u16();
  m.nonce_echo = r.u32();
  m.joint_count = r.u8();
  if (!valid_robot(robot) || !valid_sensor(sensor) || m.joint_count > kMaxJoints) return false;
  m.robot = static_cast<RobotKind>(robot);
  m.sensor = static_cast<SensorKind>(sensor);
  for (uint8_t i = 0; i < m.joint_count; ++i) {
    const uint8_t kind = r.u8();
    if (!valid_joint_kind(kind)) return false;
    m.joints[i].kind = static_cast<JointKind>(kind);
    m.joints[i].min = r.i16();
    m.joints[i].max = r.i16();
  }
  return r.ok();
}

void encode_payload(const Heartbeat& m, Writer& w) {
  w.u8(static_cast<uint8_t>(m.state));
  w.u8(static_cast<uint8_t>(m.last_fault));
  w.u16(m.bad_frames);
  w.u16(m.rx_overruns);
  w.u32(m.uptime_ms);
  w.u32(m.challenge);
}

bool decode_payload(Reader& r, Heartbeat& m) {
  const uint8_t state = r.u8();
  const uint8_t fault = r.u8();
  m.bad_frames = r.u16();
  m.rx_overruns = r.u16();
  m.uptime_ms = r.u32();
  m.challenge = r.u32();
  if (!valid_state(state) || !valid_fault(fault)) return false;
  m.state = static_cast<NodeState>(state);
  m.last_fault = static_cast<FaultCode>(fault);
  return r.ok();
}

void encode_payload(const JointCommand& m, Writer& w) {
  w.u8(static_cast<uint8_t>(m.mode));
  w.u16(m.duration_ms);
  const uint8_t n = m.count <= kMaxJoints ? m.count : kMaxJoints;
  w.u8(n);
  for (uint8_t i = 0; i < n; ++i) w.i16(m.targets[i]);
}

bool decode_payload(Reader& r, JointCommand& m) {
  const uint8_t mode = r.u8();
  m.duration_ms = r.u16();
  m.count = r.u8();
  if (!valid_mode(mode) || m.count > kMaxJoints) return false;
  m.mode = static_cast<CommandMode>(mode);
  for (uint8_t i = 0; i < m.count; ++i) m.targets[i] = r.i16();
  return r.ok();
}

void encode_payload(const SensorSample& m, Writer& w) {
  w.u32(m.sample_counter);
  w.u32(m.device_time_us);
  for (uint8_t i = 0; i < 3; ++i) w.i16(m.accel_raw[i]);
  w.u16(m.accel_lsb_per_g);
  w.u8(m.command_seq);
  w.u8(m.flags);
  const uint8_t n = m.joint_count <= kMaxJoints ? m.joint_count : kMaxJoints;
  w.u8(n);
  for (uint8_t i = 0; i < n; ++i) w.i16(m.positions[i]);
}

bool decode_payload(Reader& r, SensorSample& m) {
  m.sample_counter = r.u32();
  m.device_time_us = r.u32();
  for (uint8_t i = 0; i < 3; ++i) m.accel_raw[i] = r.i16();
  m.accel_lsb_per_g = r.u16();
  m.command_seq = r.u8();
  m.flags = r.u8();
  m.joint_count = r.u8();
  if (m.joint_count > kMaxJoints) return false;
  for (uint8_t i = 0; i < m.joint_count; ++i) m.positions[i] = r.i16();
  return r.ok();
}

void encode_payload(const Ack& m, Writer& w) {
  w.u8(m.ref_seq);
  w.u8(static_cast<uint8_t>(m.ref_type));
  w.u8(static_cast<uint8_t>(m.status));
}

bool decode_payload(Reader& r, Ack& m) {
  m.ref_seq = r.u8();
  const uint8_t type = r.u8();
  const uint8_t status = r.u8();
  if (!is_known_type(type) || !valid_status(status)) return false;
  m.ref_type = static_cast<MsgType>(type);
  m.status = static_cast<Status>(status);
  return r.ok();
}

void encode_payload(const Nack& m, Writer& w) {
  w.u8(m.ref_seq);
  w.u8(static_cast<uint8_t>(m.ref_type));
  w.u8(static_cast<uint8_t>(m.status));
  w.u8(m.board_version);
  w.u8(m.host_version);
  w.u32(m.board_schema);
  w.u32(m.host_schema);
  w.u32(m.owner_addr);
  w.u16(m.owner_port);
}

bool decode_payload(Reader& r, Nack& m) {
  m.ref_seq = r.u8();
  const uint8_t type = r.u8();
  const uint8_t status = r.u8();
  m.board_version = r.u8();
  m.host_version = r.u8();
  m.board_schema = r.u32();
  m.host_schema = r.u32();
  m.owner_addr = r.u32();
  m.owner_port = r.u16();
  // ref_type is the type the peer sent, which may be one we do not know: keep it as a raw value.
  if (!valid_status(status)) return false;
  m.ref_type = static_cast<MsgType>(type);
  m.status = static_cast<Status>(status);
  return r.ok();
}

void encode_payload(const Estop& m, Writer& w) { w.u8(m.reason); }

bool decode_payload(Reader& r, Estop& m) {
  m.reason = r.u8();
  return r.ok();
}

void encode_payload(const ClearEstop&, Writer&) {}

bool decode_payload(Reader& r, ClearEstop&) { return r.ok(); }

void encode_payload(const Fault& m, Writer& w) {
  w.u8(static_cast<uint8_t>(m.code));
  w.u16(m.detail);
}

bool decode_payload(Reader& r, Fault& m) {
  const uint8_t code = r.u8();
  m.detail = r.u16();
  if (!valid_fault(code)) return false;
  m.code = static_cast<FaultCode>(code);
  return r.ok();
}

void encode_payload(const ConfigSet& m, Writer& w) {
  w.u8(static_cast<uint8_t>(m.key));
  w.i32(m.value);
}

// Unknown keys decode (as raw values) so the node can answer UnknownKey instead of dropping them.
bool decode_payload(Reader& r, ConfigSet& m) {
  m.key = static_cast<ConfigKey>(r.u8());
  m.value = r.i32();
  return r.ok();
}

void encode_payload(const ConfigGet& m, Writer& w) { w.u8(static_cast<uint8_t>(m.key)); }

bool decode_payload(Reader& r, ConfigGet& m) {
  m.key = static_cast<ConfigKey>(r.u8());
  return r.ok();
}

void encode_payload(const ConfigValue& m, Writer& w) {
  w.u8(static_cast<uint8_t>(m.key));
  w.u8(static_cast<uint8_t>(m.status));
  w.i32(m.value);
}

bool decode_payload(Reader& r, ConfigValue& m) {
  m.key = static_cast<ConfigKey>(r.u8());
  const uint8_t status = r.u8();
  m.value = r.i32();
  if (!valid_status(status)) return false;
  m.status = static_cast<Status>(status);
  return r.ok();
}

bool is_known_config_key(ConfigKey key) { return valid_key(static_cast<uint8_t>(key)); }

}  // namespace proto
}  // namespace gaitlab
