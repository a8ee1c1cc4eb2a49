#include "firmware/core/node.hpp"

#include <math.h>

namespace gaitlab {
namespace node {

using proto::CommandMode;
using proto::FaultCode;
using proto::Frame;
using proto::JointKind;
using proto::MsgType;
using proto::NodeState;
using proto::Status;

namespace {

constexpr uint32_t kUsPerMs = 1000;
constexpr float kDegPerRad = 57.2957795f;

uint16_t saturate_u16(uint32_t v) { return v > 0xFFFF ? 0xFFFF : static_cast<uint16_t>(v); }

bool mode_fits(CommandMode mode, JointKind kind) {
  switch (mode) {
    // Relative offsets are in each joint's own units (steps or us): an all-zero one is how a host
    // asks any board for a sample without moving it.
    case CommandMode::RelativeSteps: return true;
    case CommandMode::AbsoluteSteps: return kind == JointKind::StepperSteps;
    case CommandMode::AbsoluteMicros: return kind == JointKind::ServoMicros;
  }
  return false;
}

}  // namespace

Node::Node(Hal& hal, const BoardInfo& info, const NodeConfig& config)
    : hal_(hal), info_(info), config_(config), defaults_(config) {
  // A board built with a default outside the bound gets the bound: the watchdog promise (motors
  // off within 300 ms of silence) holds for every backend, not only for what CONFIG_SET accepts.
  if (defaults_.heartbeat_timeout_ms < kMinHeartbeatTimeoutMs) defaults_.heartbeat_timeout_ms = static_cast<uint16_t>(kMinHeartbeatTimeoutMs);
  if (defaults_.heartbeat_timeout_ms > kMaxHeartbeatTimeoutMs) defaults_.heartbeat_timeout_ms = static_cast<uint16_t>(kMaxHeartbeatTimeoutMs);
  config_.heartbeat_timeout_ms = defaults_.heartbeat_timeout_ms;
  if (info_.joint_count > proto::kMaxJoints) info_.joint_count = proto::kMaxJoints;
  if (info_.up_axis > 2) info_.up_axis = 2;
  set_tilt_limit(config_.tilt_limit_deg);
}

uint16_t Node::bad_frames() const {
  return saturate_u16(static_cast<uint32_t>(rx_.counters().bad_frames()) + dropped_frames_);
}

bool Node::poll() {
  if (!started_) {
    started_ = true;
    uptime_tick_us_ = hal_.micros();
  }
  const bool more = receive();
  // Read the clock only after the frames are handled: a frame stamps last_rx_us_ with a later
  // reading, and an earlier `now` would make (now - last_rx_us_) wrap to a huge silence.
  const uint32_t now_us = hal_.micros();
  update_uptime(now_us);
  check_watchdog(now_us);
  maybe_send_heartbeat(now_us);
  maybe_finish_command(now_us);
  return more;
}

bool Node::receive() {
  uint8_t chunk[kRxChunk];
  for (size_t taken = 0; taken < kRxBytesPerPoll;) {
    const size_t n = hal_.serial_read(chunk, sizeof chunk);
    if (n == 0) return false;
    taken += n;
    for (size_t i = 0; i < n && i < sizeof chunk; ++i) {
      if (rx_.push(chunk[i])) handle_frame(rx_.frame());
      const uint16_t bad = bad_frames();
      if (bad != reported_bad_frames_) {
        reported_bad_frames_ = bad;
        hal_.on_event(Event::BadFrame, bad);
      }
    }
  }
  return true;
}

void Node::handle_frame(const Frame& frame) {
  if (frame.header.type == MsgType::Hello) {
    last_rx_us_ = hal_.micros();
    handle_hello(frame);
    return;
  }
  if (frame.header.version != proto::kProtocolVersion) {
    // Not ours to interpret; it does not count as hearing the host either.
    if (dropped_frames_ != 0xFFFF) ++dropped_frames_;
    return;
  }
  last_rx_us_ = hal_.micros();
  if (frame.header.type == MsgType::Heartbeat) return;
  if (!in_session()) {
    send_nack(frame.header.seq, frame.header.type, Status::NoSession, frame.header.version, 0);
    return;
  }
  switch (frame.header.type) {
    case MsgType::JointCommand: handle_joint_command(frame); break;
    case MsgType::Estop: handle_estop(frame); break;
    case MsgType::ClearEstop: handle_clear_estop(frame); break;
    case MsgType::ConfigSet: handle_config_set(frame); break;
    case MsgType::ConfigGet: handle_config_get(frame); break;
    default:
      send_nack(frame.header.seq, frame.header.type, Status::UnknownType, frame.header.version, 0);
      break;
  }
}

void Node::refuse_hello(uint8_t host_version, uint32_t host_schema, Status status,
                        const Frame& frame) {
  // A HELLO means a host is (re)connecting and believes there is no session: whatever ran before
  // is over, so the motors stop even though this host is refused.
  if (in_session()) stop_motors();
  state_ = NodeState::NoSession;
  send_nack(frame.header.seq, MsgType::Hello, status, host_version, host_schema);
  hal_.on_event(Event::SessionRefused, host_version);
}

void Node::handle_hello(const Frame& frame) {
  proto::Hello hello;
  const bool decoded = proto::decode_frame(frame, hello);
  if (frame.header.version != proto::kProtocolVersion) {
    // protocol_version and schema_hash open HELLO in every version: a host whose HELLO is laid
    // out otherwise (version 1's was 9 bytes) is still told which schema each side runs.
    proto::Reader prefix(frame.payload, frame.header.len);
    (void)prefix.u8();
    const uint32_t host_schema = prefix.u32();
    refuse_hello(frame.header.version, prefix.ok() ? host_schema : 0, Status::VersionMismatch,
                 frame);
    return;
  }
  if (!decoded) {
    send_nack(frame.header.seq, MsgType::Hello, Status::BadPayload, frame.header.version, 0);
    return;
  }
  if (hello.protocol_version != proto::kProtocolVersion) {
    refuse_hello(hello.protocol_version, hello.schema_hash, Status::VersionMismatch, frame);
    return;
  }
  if (hello.schema_hash != proto::kSchemaHash) {
    refuse_hello(hello.protocol_version, hello.schema_hash, Status::SchemaMismatch, frame);
    return;
  }
  // A HELLO during a session is a host reconnecting: any command in flight is abandoned.
  if (in_session()) stop_motors();
  state_ = estop_latched_ ? NodeState::Estopped : NodeState::Ready;
  start_session_config();

  proto::Capabilities caps;
  caps.protocol_version = proto::kProtocolVersion;
  caps.schema_hash = proto::kSchemaHash;
  caps.robot = info_.robot;
  caps.fw_major = info_.fw_major;
  caps.fw_minor = info_.fw_minor;
  caps.fw_patch = info_.fw_patch;
  caps.reset_cause = info_.reset_cause;
  caps.sensor = info_.sensor;
  caps.accel_lsb_per_g = info_.accel_lsb_per_g;
  caps.heartbeat_timeout_ms = config_.heartbeat_timeout_ms;
  caps.nonce_echo = hello.nonce;
  caps.joint_count = info_.joint_count;
  for (uint8_t i = 0; i < proto::kMaxJoints; ++i) caps.joints[i] = info_.joints[i];
  send(caps);
  hal_.on_event(Event::SessionStarted, 0);
}

void Node::start_session_config() {
  // A setting must not outlive the host that chose it: a 5 s watchdog left behind by one client
  // kept the motors on for 5 s after the next one died.
  config_.heartbeat_timeout_ms = defaults_.heartbeat_timeout_ms;
  set_tilt_limit(defaults_.tilt_limit_deg);
  // The board acts on these itself; config_ keeps what it really runs if it cannot go back.
  if (config_.step_rate_hz != defaults_.step_rate_hz &&
      hal_.apply_config(proto::ConfigKey::StepRateHz, defaults_.step_rate_hz)) {
    config_.step_rate_hz = defaults_.step_rate_hz;
  }
  if (config_.hold_coils != defaults_.hold_coils &&
      hal_.apply_config(proto::ConfigKey::HoldCoils, defaults_.hold_coils)) {
    config_.hold_coils = defaults_.hold_coils;
  }
}

void Node::replay_command_reply(uint8_t seq) {
  // Still executing: its one SENSOR_SAMPLE is on the way, and a second reply (or a Busy NACK)
  // would be a reply to nothing the host is waiting for.
  if (state_ == NodeState::Executing) return;
  if (executed_faulted_) {
    send_nack(seq, MsgType::JointCommand, Status::Faulted, proto::kProtocolVersion, 0);
    return;
  }
  command_seq_ = seq;
  int16_t accel[3];
  // Moved is measured again: nothing but an executed command moves the joints, so positions_before_
  // still holds where this one started.
  (void)send_sample(executed_flags_, true, accel);
}

void Node::handle_joint_command(const Frame& frame) {
  const uint8_t seq = frame.header.seq;
  proto::JointCommand cmd;
  if (!proto::decode_frame(frame, cmd)) {
    send_nack(seq, MsgType::JointCommand, Status::BadPayload, frame.header.version, 0);
    return;
  }
  const uint8_t n = info_.joint_count;
  if (cmd.count != n) {
    send_nack(seq, MsgType::JointCommand, Status::BadJointCount, frame.header.version, 0);
    return;
  }
  for (uint8_t i = 0; i < n; ++i) {
    if (!mode_fits(cmd.mode, info_.joints[i].kind)) {
      send_nack(seq, MsgType::JointCommand, Status::BadMode, frame.header.version, 0);
      return;
    }
  }
  if ((frame.header.flags & proto::kFlagRetransmit) != 0 && executed_any_ &&
      seq == executed_seq_) {
    replay_command_reply(seq);
    return;
  }
  if (state_ == NodeState::Executing) {
    send_nack(seq, MsgType::JointCommand, Status::Busy, frame.header.version, 0);
    return;
  }
  if (state_ == NodeState::Faulted) {
    send_nack(seq, MsgType::JointCommand, Status::Faulted, frame.header.version, 0);
    return;
  }
  command_seq_ = seq;
  if (state_ == NodeState::Estopped) {
    int16_t accel[3];
    (void)send_sample(proto::kSampleEstopped, false, accel);
    return;
  }

  hal_.joints_read(positions_before_, n);
  int16_t targets[proto::kMaxJoints];
  uint16_t clamped_mask = 0;
  for (uint8_t i = 0; i < n; ++i) {
    int32_t target = cmd.targets[i];
    if (cmd.mode == CommandMode::RelativeSteps) target += positions_before_[i];
    const proto::JointSpec& spec = info_.joints[i];
    if (target < spec.min) {
      target = spec.min;
      clamped_mask = static_cast<uint16_t>(clamped_mask | (1u << i));
    } else if (target > spec.max) {
      target = spec.max;
      clamped_mask = static_cast<uint16_t>(clamped_mask | (1u << i));
    }
    targets[i] = static_cast<int16_t>(target);
  }
  pending_flags_ = 0;
  if (clamped_mask != 0) {
    pending_flags_ |= proto::kSampleClamped;
    hal_.on_event(Event::Clamped, clamped_mask);
  }
  command_duration_ms_ = cmd.duration_ms;
  command_start_us_ = hal_.micros();
  state_ = NodeState::Executing;
  executed_any_ = true;
  executed_seq_ = seq;
  executed_flags_ = pending_flags_;
  executed_faulted_ = false;
  hal_.joints_move(targets, n, cmd.duration_ms);
}

void Node::handle_estop(const Frame& frame) {
  // A malformed ESTOP still stops: refusing an emergency stop over a payload detail helps no one.
  proto::Estop estop;
  if (!proto::decode_frame(frame, estop)) estop.reason = 0;
  stop_motors();
  if (state_ == NodeState::Executing) {
    // The command in flight still gets its one reply.
    int16_t accel[3];
    executed_flags_ = static_cast<uint8_t>(pending_flags_ | proto::kSampleEstopped);
    (void)send_sample(executed_flags_, true, accel);
  }
  state_ = NodeState::Estopped;
  estop_latched_ = true;
  hal_.on_event(Event::Estop, estop.reason);
  send_ack(frame, Status::Ok);
}

void Node::handle_clear_estop(const Frame& frame) {
  if (state_ == NodeState::Estopped || state_ == NodeState::Faulted) {
    estop_latched_ = false;
    state_ = NodeState::Ready;
    hal_.on_event(Event::EstopCleared, 0);
  }
  send_ack(frame, Status::Ok);
}

int32_t Node::config_value(proto::ConfigKey key) const {
  switch (key) {
    case proto::ConfigKey::HeartbeatTimeoutMs: return config_.heartbeat_timeout_ms;
    case proto::ConfigKey::StepRateHz: return config_.step_rate_hz;
    case proto::ConfigKey::HoldCoils: return config_.hold_coils;
    case proto::ConfigKey::TiltLimitDeg: return config_.tilt_limit_deg;
  }
  return 0;
}

void Node::handle_config_set(const Frame& frame) {
  proto::ConfigSet set;
  if (!proto::decode_frame(frame, set)) {
    send_nack(frame.header.seq, MsgType::ConfigSet, Status::BadPayload, frame.header.version, 0);
    return;
  }
  proto::ConfigValue reply;
  reply.key = set.key;
  if (!proto::is_known_config_key(set.key)) {
    reply.status = Status::UnknownKey;
    reply.value = 0;
    send(reply);
    return;
  }
  const int32_t v = set.value;
  bool ok = false;
  switch (set.key) {
    case proto::ConfigKey::HeartbeatTimeoutMs:
      ok = v >= kMinHeartbeatTimeoutMs && v <= kMaxHeartbeatTimeoutMs;
      if (ok) config_.heartbeat_timeout_ms = static_cast<uint16_t>(v);
      break;
    case proto::ConfigKey::StepRateHz:
      ok = v >= kMinStepRateHz && v <= kMaxStepRateHz && hal_.apply_config(set.key, v);
      if (ok) config_.step_rate_hz = v;
      break;
    case proto::ConfigKey::HoldCoils:
      ok = (v == 0 || v == 1) && hal_.apply_config(set.key, v);
      if (ok) config_.hold_coils = v;
      break;
    case proto::ConfigKey::TiltLimitDeg:
      ok = v >= 0 && v <= kMaxTiltLimitDeg;
      if (ok) set_tilt_limit(static_cast<uint8_t>(v));
      break;
  }
  reply.status = ok ? Status::Ok : Status::BadValue;
  reply.value = config_value(set.key);
  send(reply);
}

void Node::handle_config_get(const Frame& frame) {
  proto::ConfigGet get;
  if (!proto::decode_frame(frame, get)) {
    send_nack(frame.header.seq, MsgType::ConfigGet, Status::BadPayload, frame.header.version, 0);
    return;
  }
  proto::ConfigValue reply;
  reply.key = get.key;
  const bool known = proto::is_known_config_key(get.key);
  reply.status = known ? Status::Ok : Status::UnknownKey;
  reply.value = known ? config_value(get.key) : 0;
  send(reply);
}

void Node::set_tilt_limit(uint8_t deg) {
  if (deg > kMaxTiltLimitDeg) deg = kMaxTiltLimitDeg;
  config_.tilt_limit_deg = deg;
  const float c = cosf(static_cast<float>(deg) / kDegPerRad);
  tilt_cos2_ = c * c;
}

void Node::check_tilt(const int16_t accel_raw[3]) {
  if (config_.tilt_limit_deg == 0) return;
  const int32_t up = static_cast<int32_t>(accel_raw[info_.up_axis]) * (info_.up_sign < 0 ? -1 : 1);
  uint32_t mag2 = 0;
  for (uint8_t i = 0; i < 3; ++i) {
    const int32_t a = accel_raw[i];
    mag2 += static_cast<uint32_t>(a * a);
  }
  if (mag2 == 0) return;  // no gravity vector (free fall or a dead sensor): nothing to measure
  // tilt > limit  <=>  up/|a| < cos(limit); with cos(limit) >= 0 a non-positive up-component is
  // beyond any limit below 90 degrees, and beyond 90 only when strictly negative.
  bool beyond;
  if (up <= 0) {
    beyond = up < 0 || config_.tilt_limit_deg < kMaxTiltLimitDeg;
  } else {
    const float up2 = static_cast<float>(up) * static_cast<float>(up);
    beyond = up2 < tilt_cos2_ * static_cast<float>(mag2);
  }
  if (!beyond) return;
  // Only on a trip: the one acos the fault report needs.
  const float cos_tilt = static_cast<float>(up) / sqrtf(static_cast<float>(mag2));
  const float deg = acosf(cos_tilt < -1.0f ? -1.0f : (cos_tilt > 1.0f ? 1.0f : cos_tilt)) * kDegPerRad;
  raise_fault(FaultCode::Tilt, static_cast<uint16_t>(deg + 0.5f));
}

void Node::update_uptime(uint32_t now_us) {
  const uint32_t elapsed_ms = (now_us - uptime_tick_us_) / kUsPerMs;
  uptime_ms_ += elapsed_ms;
  uptime_tick_us_ += elapsed_ms * kUsPerMs;
}

void Node::check_watchdog(uint32_t now_us) {
  if (!in_session()) return;
  const uint32_t silent_us = now_us - last_rx_us_;
  if (silent_us < static_cast<uint32_t>(config_.heartbeat_timeout_ms) * kUsPerMs) return;
  const uint16_t silent_ms = saturate_u16(silent_us / kUsPerMs);
  stop_motors();
  state_ = NodeState::NoSession;
  last_fault_ = FaultCode::LinkTimeout;
  proto::Fault fault;
  fault.code = FaultCode::LinkTimeout;
  fault.detail = silent_ms;
  send(fault);
  hal_.on_event(Event::LinkTimeout, silent_ms);
}

void Node::maybe_send_heartbeat(uint32_t now_us) {
  // The first poll heartbeats at once: a host that just opened the port (resetting the board)
  // waits for it before sending HELLO.
  if (heartbeat_sent_ && now_us - last_heartbeat_us_ <
                    static_cast<uint32_t>(config_.heartbeat_period_ms) * kUsPerMs) {
    return;
  }
  heartbeat_sent_ = true;
  last_heartbeat_us_ = now_us;
  proto::Heartbeat hb;
  hb.state = state_;
  hb.last_fault = last_fault_;
  hb.bad_frames = bad_frames();
  hb.rx_overruns = hal_.serial_overruns();
  hb.uptime_ms = uptime_ms_;
  hb.challenge = hal_.link_challenge();
  send(hb);

  // The tilt limit also guards a robot that is idle or in a long move, not only at samples.
  if (config_.tilt_limit_deg != 0 &&
      (state_ == NodeState::Ready || state_ == NodeState::Executing)) {
    int16_t accel[3] = {0, 0, 0};
    if (info_.sensor == proto::SensorKind::None) return;
    if (!hal_.accel_read(accel)) {
      raise_fault(FaultCode::SensorRead, 0);
      return;
    }
    check_tilt(accel);
  }
}

void Node::maybe_finish_command(uint32_t now_us) {
  if (state_ != NodeState::Executing) return;
  if (hal_.joints_busy()) return;
  if (now_us - command_start_us_ < static_cast<uint32_t>(command_duration_ms_) * kUsPerMs) return;
  state_ = NodeState::Ready;
  int16_t accel[3];
  const bool accel_ok = send_sample(pending_flags_, true, accel);
  pending_flags_ = 0;
  if (info_.sensor == proto::SensorKind::None) return;
  if (!accel_ok) {
    raise_fault(FaultCode::SensorRead, 0);
    return;
  }
  check_tilt(accel);
}

bool Node::send_sample(uint8_t flags, bool compare_positions, int16_t accel_raw[3]) {
  const uint8_t n = info_.joint_count;
  proto::SensorSample s;
  s.sample_counter = sample_counter_++;
  s.device_time_us = hal_.micros();
  s.accel_lsb_per_g = info_.accel_lsb_per_g;
  s.command_seq = command_seq_;
  s.joint_count = n;
  for (uint8_t i = 0; i < proto::kMaxJoints; ++i) s.positions[i] = 0;
  hal_.joints_read(s.positions, n);
  if (compare_positions) {
    for (uint8_t i = 0; i < n; ++i) {
      if (s.positions[i] != positions_before_[i]) flags |= proto::kSampleMoved;
    }
  }
  accel_raw[0] = accel_raw[1] = accel_raw[2] = 0;
  const bool accel_ok = info_.sensor != proto::SensorKind::None && hal_.accel_read(accel_raw);
  if (!accel_ok) {
    accel_raw[0] = accel_raw[1] = accel_raw[2] = 0;
    flags |= proto::kSampleSensorFault;
  }
  for (uint8_t i = 0; i < 3; ++i) s.accel_raw[i] = accel_raw[i];
  s.flags = flags;
  send(s);
  return accel_ok;
}

void Node::raise_fault(FaultCode code, uint16_t detail) {
  const bool was_executing = state_ == NodeState::Executing;
  stop_motors();
  if (in_session()) state_ = NodeState::Faulted;
  last_fault_ = code;
  proto::Fault fault;
  fault.code = code;
  fault.detail = detail;
  send(fault);
  // The interrupted command still gets its one reply.
  if (was_executing) {
    executed_faulted_ = true;
    send_nack(command_seq_, MsgType::JointCommand, Status::Faulted, proto::kProtocolVersion, 0);
  }
  hal_.on_event(Event::Fault, static_cast<uint16_t>(code));
}

void Node::stop_motors() { hal_.joints_stop(); }

template <typename T>
void Node::send(const T& msg) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = tx_.write(msg, buf, sizeof buf);
  if (n == 0) return;
  if (!hal_.send_frame(buf, n) && tx_short_writes_ != 0xFFFF) ++tx_short_writes_;
}

void Node::send_ack(const Frame& frame, Status status) {
  proto::Ack ack;
  ack.ref_seq = frame.header.seq;
  ack.ref_type = frame.header.type;
  ack.status = status;
  send(ack);
}

void Node::send_nack(uint8_t ref_seq, MsgType ref_type, Status status, uint8_t host_version,
                     uint32_t host_schema) {
  proto::Nack nack;
  nack.ref_seq = ref_seq;
  nack.ref_type = ref_type;
  nack.status = status;
  nack.board_version = proto::kProtocolVersion;
  nack.host_version = host_version;
  nack.board_schema = proto::kSchemaHash;
  nack.host_schema = host_schema;
  nack.owner_addr = 0;  // only brat-node's TCP front end, which knows the owner, refuses with InUse
  nack.owner_port = 0;
  send(nack);
}

}  // namespace node
}  // namespace gaitlab
