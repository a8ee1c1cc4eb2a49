#pragma once
// The node: the one state machine that every board runs (docs/protocol.md, "State machine").
// Call poll() from the main loop as often as possible; it never blocks.
#include "common/frame.hpp"
#include "firmware/core/hal.hpp"

namespace gaitlab {
namespace node {

// The board's defaults. Every accepted HELLO starts its session from them again, whatever a previous
// host configured (docs/protocol.md, "Configuration").
struct NodeConfig {
  uint16_t heartbeat_timeout_ms = 250;  // no valid frame for this long => motors off, FAULT
  uint16_t heartbeat_period_ms = 100;   // how often the node sends HEARTBEAT
  uint8_t tilt_limit_deg = 0;           // 0 = off; else motors off and FAULT tilt beyond it
  int32_t step_rate_hz = 500;           // reported/updated through CONFIG_*; the board applies it
  int32_t hold_coils = 0;
};

// Accepted ranges of CONFIG_SET values (docs/protocol.md, "Configuration"). The watchdog's upper
// bound is the safety promise: whatever a host configures, the motors stop at most 300 ms after it
// falls silent.
constexpr int32_t kMinHeartbeatTimeoutMs = 50;
constexpr int32_t kMaxHeartbeatTimeoutMs = 300;
constexpr int32_t kMinStepRateHz = 1;
constexpr int32_t kMaxStepRateHz = 2000;
constexpr int32_t kMaxTiltLimitDeg = 90;

// Serial bytes taken per serial_read call: small enough for the AVR stack.
constexpr size_t kRxChunk = 32;
// Serial bytes one poll() takes at most. Reading until the board has no more never returns under a
// stream at line rate that the node serves more slowly than it arrives (a HELLO flood: every HELLO
// costs a CAPABILITIES), and the Mega's main loop, which kicks the hardware watchdog, stopped coming
// round (WDRF resets). 128 bytes are more than the largest wire frame (105) and 5 ms of line at
// 250000 baud; what waits longer is dropped where it is buffered and counted there (the UART ring's
// overruns, then the receiver's bad frames).
constexpr size_t kRxBytesPerPoll = 4 * kRxChunk;

class Node {
 public:
  Node(Hal& hal, const BoardInfo& info, const NodeConfig& config = NodeConfig());

  // Returns true when it stopped at kRxBytesPerPoll with input possibly left: a caller that would
  // block waiting for input (brat-node's poll(2)) should call again at once.
  bool poll();

  proto::NodeState state() const { return state_; }
  const proto::RxCounters& rx_counters() const { return rx_.counters(); }
  const NodeConfig& config() const { return config_; }
  // Sends a FAULT, stops the motors and enters Faulted (boards call this for sensor/driver faults).
  void raise_fault(proto::FaultCode code, uint16_t detail);

  proto::FaultCode last_fault() const { return last_fault_; }
  // True while an ESTOP is latched, even across a link timeout, a fault or a new session.
  bool estop_latched() const { return estop_latched_; }
  // Frames that decoded but were dropped by the node (another protocol version).
  uint16_t dropped_frames() const { return dropped_frames_; }
  // What HEARTBEAT reports as bad_frames: the receiver's drops plus the node's own.
  uint16_t bad_frames() const;
  // Frames send_frame refused (a full TX buffer): lost whole, so the host's receiver never sees part of one.
  uint16_t tx_short_writes() const { return tx_short_writes_; }

 private:
  bool in_session() const { return state_ != proto::NodeState::NoSession; }
  bool receive();
  void start_session_config();
  void replay_command_reply(uint8_t seq);
  void handle_frame(const proto::Frame& frame);
  void handle_hello(const proto::Frame& frame);
  void handle_joint_command(const proto::Frame& frame);
  void handle_estop(const proto::Frame& frame);
  void handle_clear_estop(const proto::Frame& frame);
  void handle_config_set(const proto::Frame& frame);
  void handle_config_get(const proto::Frame& frame);
  void refuse_hello(uint8_t host_version, uint32_t host_schema, proto::Status status,
                    const proto::Frame& frame);
  void update_uptime(uint32_t now_us);
  void check_watchdog(uint32_t now_us);
  void maybe_send_heartbeat(uint32_t now_us);
  void maybe_finish_command(uint32_t now_us);
  // Reads joints and accelerometer into a SENSOR_SAMPLE and sends it. Returns whether the
  // accelerometer answered and leaves its reading in accel_raw, so the safety checks judge the same
  // values the host saw.
  bool send_sample(uint8_t flags, bool compare_positions, int16_t accel_raw[3]);
  void check_tilt(const int16_t accel_raw[3]);
  void set_tilt_limit(uint8_t deg);
  int32_t config_value(proto::ConfigKey key) const;
  template <typename T> void send(const T& msg);
  void send_ack(const proto::Frame& frame, proto::Status status);
  void send_nack(uint8_t ref_seq, proto::MsgType ref_type, proto::Status status,
                 uint8_t host_version, uint32_t host_schema);
  void stop_motors();

  Hal& hal_;
  BoardInfo info_;
  NodeConfig config_;
  NodeConfig defaults_;
  proto::FrameReceiver rx_;
  proto::FrameWriter tx_;
  proto::NodeState state_ = proto::NodeState::NoSession;
  proto::FaultCode last_fault_ = proto::FaultCode::None;
  bool started_ = false;  // poll() has run once: the clock is read there, not in the constructor
  bool estop_latched_ = false;
  bool heartbeat_sent_ = false;
  uint32_t last_rx_us_ = 0;
  uint32_t last_heartbeat_us_ = 0;
  // Uptime accumulates in ms so it outlives the 71.6-minute wrap of micros().
  uint32_t uptime_tick_us_ = 0;
  uint32_t uptime_ms_ = 0;
  uint32_t sample_counter_ = 0;
  // The executing (or last) JOINT_COMMAND: its seq for the reply, when it started, how long it runs.
  uint8_t command_seq_ = 0;
  uint8_t pending_flags_ = 0;
  uint32_t command_start_us_ = 0;
  uint16_t command_duration_ms_ = 0;
  int16_t positions_before_[proto::kMaxJoints] = {};
  // The last JOINT_COMMAND this node executed since power-up, across sessions, so that a
  // retransmission of it (kFlagRetransmit, same seq) is answered instead of run again:
  // executed_flags_ are its reply's Clamped/Estopped flags (Moved is measured again against
  // positions_before_, which only an executed command overwrites).
  bool executed_any_ = false;
  uint8_t executed_seq_ = 0;
  uint8_t executed_flags_ = 0;
  bool executed_faulted_ = false;  // a fault interrupted it; its reply was NACK Faulted
  uint16_t reported_bad_frames_ = 0;
  uint16_t dropped_frames_ = 0;
  uint16_t tx_short_writes_ = 0;
  // cos²(tilt limit), computed once per limit change so samples need no trigonometry.
  float tilt_cos2_ = 0.0f;
};

}  // namespace node
}  // namespace gaitlab
