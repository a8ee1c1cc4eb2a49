#include "sim/emu/brat_rig.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/emu/brat_sim_hal.hpp"

namespace gaitlab::sim {

namespace {
constexpr double kMaxCatchUpS = 0.5;
constexpr double kMaxStepsPerAdvanceS = 0.005;
constexpr double kStandBeforePowerOnS = 0.3;
constexpr double kRoomTempC = 25.0;
}  // namespace

BratRig::BratRig(std::vector<pi::JointConfig> wiring, uint64_t seed)
    : wiring_(std::move(wiring)), model_(BratConfig{}, seed) {
  if (wiring_.size() != 6) throw std::invalid_argument("brat rig: wiring has " + std::to_string(wiring_.size()) + " joints, not 6");
  // The robot has stood a moment before anyone connects: its feet have taken its weight, so the
  // first sample a host reads is the ~1 g of standing, not the bounce of landing (0.9..1.2 g).
  // step() also takes the power-on sample: the MPU6050 measures even before brat-node wakes it (it
  // just does not update its registers while asleep).
  for (double t = 0.0; t < kStandBeforePowerOnS; t += model_.dt_s()) step();
}

void BratRig::receive_ssc32(const uint8_t* data, size_t len) { ssc32_.receive(data, len); }

std::vector<uint8_t> BratRig::take_ssc32_output() { return ssc32_.take_output(); }

double BratRig::logical_pulse_us(int joint) const {
  const pi::JointConfig& w = wiring_[static_cast<size_t>(joint)];
  const double pulse = ssc32_.pulse_us(w.channel);
  if (pulse <= 0.0) return 0.0;
  // brat-node's own inverse; 1 us of rounding is 0.09 degrees.
  return pi::pulse_to_logical(w, static_cast<int>(std::lround(pulse)));
}

void BratRig::step() {
  const double dt = model_.dt_s();
  ssc32_.advance(dt);
  std::array<double, 6> logical{};
  for (int j = 0; j < 6; ++j) logical[static_cast<size_t>(j)] = logical_pulse_us(j);
  apply_logical_pulses(model_, logical);
  model_.step();
  mpu_.set_sample(model_.accel_g(), model_.gyro_dps(), kRoomTempC);
}

bool BratRig::advance(double wall_elapsed_s) {
  debt_s_ = std::min(debt_s_ + std::max(0.0, wall_elapsed_s), kMaxCatchUpS);
  const double dt = model_.dt_s();
  for (double paid = 0.0; debt_s_ >= dt && paid < kMaxStepsPerAdvanceS; paid += dt) {
    debt_s_ -= dt;
    step();
  }
  return debt_s_ >= dt;
}

nlohmann::json truth_json(const BratTruth& t) {
  return {{"sim_time_s", t.sim_time_s}, {"x", t.x},       {"y", t.y},         {"z", t.z},
          {"roll", t.roll},             {"pitch", t.pitch}, {"yaw", t.yaw},   {"distance", t.distance},
          {"fallen", t.fallen}};
}

}  // namespace gaitlab::sim
