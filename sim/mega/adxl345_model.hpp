#pragma once
// ADXL345 in full-resolution mode (datasheet Rev. G, table 1: 3.9 mg/LSB => 256 LSB/g; 13-bit
// output in the +/-16 g range). It measures specific force (proper acceleration minus gravity), so
// a sensor at rest reads +1 g along the axis that points up.
#include <cstdint>

namespace gaitlab::sim {

struct Adxl345Params {
  double lsb_per_g = 256.0;    // full resolution, 3.9 mg/LSB
  double noise_lsb = 2.0;      // RMS per axis: a few LSB, sensor noise plus the robot's vibration
  double bandwidth_hz = 50.0;  // BW_RATE 0x0A = 100 Hz output data rate => 50 Hz bandwidth
  double gravity_mps2 = 9.81;  // converts m/s^2 to g
};

class Adxl345Model {
 public:
  static constexpr int16_t kRawMin = -4096;  // 13-bit two's complement
  static constexpr int16_t kRawMax = 4095;

  explicit Adxl345Model(const Adxl345Params& params = {}, uint64_t seed = 1);

  // Feeds the true specific force in the sensor's axes (m/s^2) for one time step; the model's
  // low-pass stands in for the sensor's digital filter and smooths the contact solver's jitter.
  void update(const double specific_force_mps2[3], double dt_s);
  // Sets the filter state directly (start-up: the sensor has been at rest for a while).
  void reset(const double specific_force_mps2[3]);

  // The output registers for sample `sample_index`. The noise is a pure function of (seed,
  // sample_index, axis), so reading the same sample twice gives the same value and the sequence
  // does not depend on how often the firmware polls.
  void read_raw(int16_t out[3], uint64_t sample_index) const;
  // The filtered specific force in g, without noise or quantisation.
  void read_g(double out[3]) const;

  const Adxl345Params& params() const { return params_; }

 private:
  double gaussian(uint64_t sample_index, int axis) const;

  Adxl345Params params_;
  uint64_t seed_;
  double filtered_mps2_[3] = {0.0, 0.0, 0.0};
};

}  // namespace gaitlab::sim
