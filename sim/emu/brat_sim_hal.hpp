#pragma once
// The node's HAL on a simulated BRAT: the joints go through brat-node's own SSC-32 driver
// (firmware/pi/ssc32_driver.hpp) over an in-memory link to the emulated SSC-32 (sim/devices), so a
// move is the driver's bytes with exactly the controller's group-move timing, busy is what `Q`
// answers and positions are what `QP` reads back (10 us steps), as brat-node sees them on the real
// robot. Channels 0..5 carry the joints in
// protocol order with logical pulses (no wiring map in-process: the map only matters between
// brat-node and real servos). The accelerometer is the MPU6050 at +-2 g.
#include <array>
#include <vector>

#include "firmware/pi/ssc32_driver.hpp"
#include "sim/brat/brat_model.hpp"
#include "sim/devices/ssc32_emulator.hpp"
#include "sim/devices/ssc32_memory_link.hpp"
#include "sim/emu/sim_hal.hpp"

namespace gaitlab::sim {

// Drives the model's servos from logical pulses: 0 (a channel never commanded) counts as neutral.
void apply_logical_pulses(BratModel& model, const std::array<double, 6>& logical_us);

class BratSimHal final : public SimHalBase {
 public:
  static constexpr int kJoints = 6;
  static constexpr int kLsbPerG = 16384;  // MPU6050 at +-2 g

  BratSimHal(BratModel& model, const std::array<proto::JointSpec, kJoints>& limits);

  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override;
  bool joints_busy() override;
  void joints_read(int16_t* positions, uint8_t count) override;
  void joints_stop() override;  // hold: every servo stays where QP reads its pulse now
  bool accel_read(int16_t raw[3]) override;

  void step_physics() override;
  double dt_s() const override { return model_.dt_s(); }
  uint64_t physics_steps() const override { return steps_; }
  node::BoardInfo board_info() const override;

  const Ssc32Emulator& controller() const { return ssc32_; }
  // Every channel to neutral at once (power-on, and a world reset): what brat-node does at start.
  void stand_neutral();

 private:
  // The link cannot fail in memory: a status other than Ok is a bug here, thrown as logic_error.
  static void check(pi::Ssc32Status status, const char* what);

  BratModel& model_;
  std::array<proto::JointSpec, kJoints> limits_;
  Ssc32Emulator ssc32_;
  Ssc32MemoryLink link_{ssc32_};
  pi::Ssc32Driver driver_{link_};
  std::vector<int> channels_;
  uint64_t steps_ = 0;
};

}  // namespace gaitlab::sim
