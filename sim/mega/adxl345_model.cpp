#include "sim/mega/adxl345_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/splitmix64.hpp"

namespace gaitlab::sim {
namespace {


double unit_open(uint64_t bits) {
  // 53 random bits mapped into (0, 1): never 0, so log() below is finite.
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

}  // namespace

Adxl345Model::Adxl345Model(const Adxl345Params& params, uint64_t seed)
    : params_(params), seed_(splitmix64(seed)) {}

void Adxl345Model::reset(const double specific_force_mps2[3]) {
  std::copy(specific_force_mps2, specific_force_mps2 + 3, filtered_mps2_);
}

void Adxl345Model::update(const double specific_force_mps2[3], double dt_s) {
  const double tau_s = 1.0 / (2.0 * std::numbers::pi * params_.bandwidth_hz);
  const double k = dt_s / (tau_s + dt_s);
  for (int i = 0; i < 3; ++i) filtered_mps2_[i] += k * (specific_force_mps2[i] - filtered_mps2_[i]);
}

void Adxl345Model::read_g(double out[3]) const {
  for (int i = 0; i < 3; ++i) out[i] = filtered_mps2_[i] / params_.gravity_mps2;
}

double Adxl345Model::gaussian(uint64_t sample_index, int axis) const {
  const uint64_t key = splitmix64(seed_ ^ splitmix64(sample_index * 4 + static_cast<uint64_t>(axis)));
  const double u1 = unit_open(key);
  const double u2 = unit_open(splitmix64(key));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

void Adxl345Model::read_raw(int16_t out[3], uint64_t sample_index) const {
  double g[3];
  read_g(g);
  for (int i = 0; i < 3; ++i) {
    const double lsb = g[i] * params_.lsb_per_g + params_.noise_lsb * gaussian(sample_index, i);
    out[i] = static_cast<int16_t>(std::clamp(std::lround(lsb), static_cast<long>(kRawMin),
                                             static_cast<long>(kRawMax)));
  }
}

}  // namespace gaitlab::sim
