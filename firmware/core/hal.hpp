#pragma once
// The node's view of a board: everything hardware goes through this interface (AP_HAL style). The
// Mega firmware, the Pi program and the emulator each implement it once; tests use a fake.
#include "common/compat.hpp"
#include "common/messages.hpp"

namespace gaitlab {
namespace node {

// What the node tells its board about, so a board can light LEDs, log, or print emulator events.
enum class Event : uint8_t {
  SessionStarted,  // detail: 0
  SessionRefused,  // detail: the host's protocol version
  LinkTimeout,     // detail: ms since the last valid frame; motors are already off
  Estop,           // detail: reason
  EstopCleared,    // detail: 0
  BadFrame,        // detail: running count of dropped frames (as HEARTBEAT bad_frames reports it)
  Fault,           // detail: FaultCode
  Clamped,         // detail: bit mask of clamped joints
};

class Hal {
 public:
  // Non-blocking: copy up to `cap` received bytes into `buf`, return how many.
  virtual size_t serial_read(uint8_t* buf, size_t cap) = 0;
  // Queues one whole frame for sending, or nothing when it does not fit now. Part of a frame would
  // be worse than none: the host's receiver drops it, and its missing end spoils the next frame too.
  // Not virtual, so no backend can answer "TX full" its own way.
  bool send_frame(const uint8_t* frame, size_t len) {
    if (serial_tx_free() < len) return false;
    return serial_write(frame, len) == len;
  }
  // Free-running microsecond clock; wraps at 2^32 (compare with wrap-safe differences only).
  virtual uint32_t micros() = 0;

  // Start moving every joint to the absolute `targets` (joint units, already within the soft
  // limits) over `duration_ms` (0: as fast as the joint's rate limit allows). Energises the motors.
  virtual void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) = 0;
  // True while any joint is still travelling towards its target.
  virtual bool joints_busy() = 0;
  // Current joint positions in joint units.
  virtual void joints_read(int16_t* positions, uint8_t count) = 0;
  // Stop every motor now: steppers de-energise their coils, servos hold their current pose.
  virtual void joints_stop() = 0;

  // Raw accelerometer LSBs in the sensor's own axes; false when the sensor did not answer.
  GAITLAB_NODISCARD virtual bool accel_read(int16_t raw[3]) = 0;
  // Bytes the serial hardware lost (RX overrun) since start-up.
  virtual uint16_t serial_overruns() { return 0; }

  // A CONFIG_SET the node accepted for a key the board acts on (StepRateHz, HoldCoils; already
  // range-checked). Return false when the board cannot apply it: the host then gets BadValue.
  virtual bool apply_config(proto::ConfigKey key, int32_t value) {
    (void)key;
    (void)value;
    return true;
  }

  // What the node puts in every HEARTBEAT's challenge: the value the next HELLO's auth must answer
  // (brat-node with a shared secret). Boards without a secret keep 0.
  virtual uint32_t link_challenge() { return 0; }

  virtual void on_event(Event event, uint16_t detail) {
    (void)event;
    (void)detail;
  }

 protected:
  // Room in the TX buffer now. Only send_frame fills it, so the room can only grow (a UART ISR
  // draining it) between this answer and the write that follows.
  virtual size_t serial_tx_free() = 0;
  // Queues bytes that serial_tx_free said fit; returns how many it took (all of them, for a backend
  // that keeps its word).
  virtual size_t serial_write(const uint8_t* data, size_t len) = 0;

  // Not virtual and protected: nothing deletes a board through this interface, and a virtual
  // destructor would drag operator delete into the heap-free AVR build.
  ~Hal() = default;
};

// Static facts of a board, reported in CAPABILITIES.
struct BoardInfo {
  proto::RobotKind robot;
  uint8_t fw_major;
  uint8_t fw_minor;
  uint8_t fw_patch;
  uint8_t reset_cause;
  proto::SensorKind sensor;
  uint16_t accel_lsb_per_g;
  // Index (0..2) of the accelerometer axis that points up when the robot stands level, and its
  // sign; the board's own tilt limit is measured against it.
  uint8_t up_axis;
  int8_t up_sign;
  uint8_t joint_count;
  proto::JointSpec joints[proto::kMaxJoints];
};

}  // namespace node
}  // namespace gaitlab
