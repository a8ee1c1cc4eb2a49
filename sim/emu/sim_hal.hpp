#pragma once
// The node's HAL on a simulated board. SimHalBase is what every robot shares: a microsecond clock
// the emulator advances, byte queues in both directions, the event callback. Each robot adds its
// joints and sensor over its physics model: MegaSimHal (StepperBank + ADXL345 on a MegaModel) here,
// BratSimHal (SSC-32-timed servos + MPU6050 on a BratModel) in brat_sim_hal.hpp. It is the
// emulator's only link to the node, the same interface the real boards implement.
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <vector>

#include "firmware/core/hal.hpp"
#include "firmware/mega/stepper_bank.hpp"
#include "sim/mega/mega_model.hpp"

namespace gaitlab::sim {

class SimHalBase : public node::Hal {
 public:
  using EventCallback = std::function<void(node::Event, uint16_t)>;
  virtual ~SimHalBase() = default;

  // --- node::Hal, the shared part ---
  size_t serial_read(uint8_t* buf, size_t cap) override;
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
  // The emulator hands every byte to its host as soon as the node has run, so nothing backs up
  // here and no frame is refused.
  size_t serial_tx_free() override { return std::numeric_limits<size_t>::max(); }
  size_t serial_write(const uint8_t* data, size_t len) override;

  uint64_t now_us_ = 0;

 private:
  std::deque<uint8_t> from_host_;
  std::vector<uint8_t> to_host_;
  EventCallback on_event_;
};

// The Mega's joints are the firmware's own StepperBank (firmware/mega/stepper_bank.hpp), ticked at
// its real rate (StepperBank::kTickHz) in simulated time, its coil outputs driving the model's
// rotors: a move takes here the time it takes on the board, to the physics step (1 ms), and the
// node's sample is taken when the bank arrives, as on the board (no settle of the emulator's own).
class MegaSimHal final : public SimHalBase {
 public:
  // Throws std::invalid_argument when the model's dt is not a whole number of bank ticks.
  explicit MegaSimHal(MegaModel& model);

  // As firmware/mega/avr_board.cpp's MegaHal, without its interrupt masking.
  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override;
  bool joints_busy() override;
  void joints_read(int16_t* positions, uint8_t count) override;
  void joints_stop() override;
  bool accel_read(int16_t raw[3]) override;
  bool apply_config(proto::ConfigKey key, int32_t value) override;

  // The bank's ticks of one physics step (its coils into the model), then the step.
  void step_physics() override;
  double dt_s() const override { return model_.dt(); }
  uint64_t physics_steps() const override { return model_.step_count(); }
  node::BoardInfo board_info() const override;
  const mega::StepperBank& steppers() const { return bank_; }

 private:
  void write_coils();

  MegaModel& model_;
  mega::StepperBank bank_;
  uint32_t ticks_per_step_;
};

}  // namespace gaitlab::sim
