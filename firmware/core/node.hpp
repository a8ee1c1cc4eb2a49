#pragma once
// The node: the one state machine that every board runs (docs/protocol.md, "State machine").
// Call poll() from the main loop as often as possible; it never blocks.
#include "common/frame.hpp"
#include "firmware/core/hal.hpp"

namespace gaitlab {
namespace node {

struct NodeConfig {
  uint16_t heartbeat_timeout_ms = 250;  // no valid frame for this long => motors off, FAULT
  uint16_t heartbeat_period_ms = 100;   // how often the node sends HEARTBEAT
  uint8_t tilt_limit_deg = 0;           // 0 = off; else motors off and FAULT tilt beyond it
  int32_t step_rate_hz = 500;           // reported/updated through CONFIG_*; the board applies it
  int32_t hold_coils = 0;
};

class Node {
 public:
  Node(Hal& hal, const BoardInfo& info, const NodeConfig& config = NodeConfig());

  void poll();

  proto::NodeState state() const { return state_; }
  const proto::RxCounters& rx_counters() const { return rx_.counters(); }
  const NodeConfig& config() const { return config_; }
  // Sends a FAULT, stops the motors and enters Faulted (boards call this for sensor/driver faults).
  void raise_fault(proto::FaultCode code, uint16_t detail);

 private:
  // Implementation-defined members; see node.cpp.
  void handle_frame(const proto::Frame& frame);
  void handle_hello(const proto::Frame& frame);
  void handle_joint_command(const proto::Frame& frame);
  void handle_config_set(const proto::Frame& frame);
  void handle_config_get(const proto::Frame& frame);
  void check_watchdog(uint32_t now_us);
  void maybe_send_heartbeat(uint32_t now_us);
  void finish_command();
  void send_sample(uint8_t extra_flags);
  template <typename T> void send(const T& msg);
  void send_ack(const proto::Frame& frame, proto::Status status);
  void send_nack(const proto::Frame& frame, proto::Status status, uint8_t host_version,
                 uint32_t host_schema);
  void stop_motors();

  Hal& hal_;
  BoardInfo info_;
  NodeConfig config_;
  proto::FrameReceiver rx_;
  proto::FrameWriter tx_;
  proto::NodeState state_ = proto::NodeState::NoSession;
  proto::FaultCode last_fault_ = proto::FaultCode::None;
  uint32_t last_rx_us_ = 0;
  uint32_t last_heartbeat_us_ = 0;
  uint32_t start_us_ = 0;
  uint32_t sample_counter_ = 0;
  uint8_t command_seq_ = 0;
  uint8_t pending_flags_ = 0;
  uint16_t reported_bad_frames_ = 0;
  bool link_alive_ = false;
};

}  // namespace node
}  // namespace gaitlab
