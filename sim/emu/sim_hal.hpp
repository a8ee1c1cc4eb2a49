#pragma once
// The node's HAL on a simulated board. SimHalBase is what every robot shares: a microsecond clock
// the emulator advances, byte queues in both directions, the event callback. Each robot adds its
// joints and sensor over its physics model: MegaSimHal (steppers + ADXL345 on a MegaModel) here,
// BratSimHal (SSC-32-timed servos + MPU6050 on a BratModel) in brat_sim_hal.hpp. It is the
// emulator's only link to the node, the same interface the real boards implement.
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "firmware/core/hal.hpp"
#include "sim/mega/mega_model.hpp"

namespace gaitlab::sim {

class SimHalBase : public node::Hal {
 public:
  using EventCallback = std::function<void(node::Event, uint16_t)>;
  virtual ~SimHalBase() = default;

  // --- node::Hal, the shared part ---
  size_t serial_read(uint8_t* buf, size_t cap) override;
  size_t serial_write(const uint8_t* data, size_t len) override;
  uint32_t micros() override { return static_cast<uint32_t>(now_us_); }
  void on_event(node::Event event, uint16_t detail) override;

  // --- the emulator's side ---
  void push_from_host(const uint8_t* data, size_t len);
  size_t take_for_host(uint8_t* out, size_t cap);
  size_t pending_for_host() const { return to_host_.size(); }
  void advance_clock_us(uint64_t us) { now_us_ += us; }
  uint64_t now_us() const { return now_us_; }
  void set_event_callback(EventCallback cb) { on_event_ = std::move(cb); }

  // One physics step of the robot; moves the clock by its dt.
  virtual void step_physics() = 0;
  virtual double dt_s() const = 0;
  virtual uint64_t physics_steps() const = 0;
  // What CAPABILITIES reports for this board.
  virtual node::BoardInfo board_info() const = 0;

 protected:
  uint64_t now_us_ = 0;

 private:
  std::deque<uint8_t> from_host_;
  std::vector<uint8_t> to_host_;
  EventCallback on_event_;
};

class MegaSimHal final : public SimHalBase {
 public:
  // settle_s: how long joints_busy() stays true after the steppers stop, so the sample the node
  // takes at the end of a command sees the body after the move's transient, at a fixed delay.
  explicit MegaSimHal(MegaModel& model, double settle_s = 0.02);

  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override;
  bool joints_busy() override;
  void joints_read(int16_t* positions, uint8_t count) override;
  void joints_stop() override;
  bool accel_read(int16_t raw[3]) override;
  bool apply_config(proto::ConfigKey key, int32_t value) override;

  // One physics step of the model; also runs the settle timer and releases idle coils.
  void step_physics() override;
  double dt_s() const override { return model_.dt(); }
  uint64_t physics_steps() const override { return model_.step_count(); }
  node::BoardInfo board_info() const override;
  bool hold_coils() const { return hold_coils_; }

 private:
  MegaModel& model_;
  double settle_s_;
  double settle_left_s_ = 0.0;
  bool moving_ = false;  // a joints_move is travelling or settling
  bool hold_coils_ = false;
};

}  // namespace gaitlab::sim
