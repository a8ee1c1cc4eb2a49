#include "sim/mega/push_schedule.hpp"

#include "common/splitmix64.hpp"

namespace gaitlab::sim {

namespace {
// The pushes' draws are a stream of their own: the sensor noise uses the same seed.
constexpr uint64_t kPushStream = 0x7075736865730000ull;  // "pushes"
}  // namespace

PushSchedule::PushSchedule(const MegaPushParams& params, uint64_t seed)
    : params_(params), counter_(splitmix64(seed ^ kPushStream)) {
  current_ = draw(params_.first_s);
  next_ = draw(after(current_));
}

double PushSchedule::after(const Push& p) {
  return p.start_s + 2 * params_.ramp_s + p.hold_s + uniform(params_.gap_min_s, params_.gap_max_s);
}

double PushSchedule::uniform(double lo, double hi) {
  // splitmix64 over a counter: the same draws on every standard library (std's distributions differ).
  const double u = static_cast<double>(splitmix64(counter_++) >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

PushSchedule::Push PushSchedule::draw(double start_s) {
  Push p;
  p.start_s = start_s;
  p.hold_s = uniform(params_.hold_min_s, params_.hold_max_s);
  const double magnitude = uniform(params_.force_min_n, params_.force_max_n);
  p.force_n = uniform(0.0, 1.0) < 0.5 ? -magnitude : magnitude;
  return p;
}

double PushSchedule::force_n(double t_s) {
  if (!params_.enabled) return 0.0;
  while (t_s >= next_.start_s) {
    current_ = next_;
    next_ = draw(after(current_));
  }
  const double into = t_s - current_.start_s;
  if (into < 0) return 0.0;
  const double ramp = params_.ramp_s;
  double level = 0.0;
  if (into < ramp) {
    level = ramp > 0 ? into / ramp : 1.0;
  } else if (into < ramp + current_.hold_s) {
    level = 1.0;
  } else if (into < 2 * ramp + current_.hold_s) {
    level = ramp > 0 ? (2 * ramp + current_.hold_s - into) / ramp : 0.0;
  }
  return level * current_.force_n;
}

}  // namespace gaitlab::sim
