#pragma once
// The `heuristic` controller at the end of Gymnasium's bipedal_walker.py, action for action.
//
// numpy 2 (NEP 50) arithmetic is reproduced: the observation is float32, and a Python float meeting
// a float32 scalar is cast to float32 first, so every expression that touches s[...] is float32
// (including comparisons such as s[2] > SPEED). The knee target stays a Python float until it is
// taken from s. The action array is float64 and holds those float32 values halved and clipped.
// A target of exactly 0.0 counts as unset, as `if hip_targ[0]:` does in Python.
#include <algorithm>
#include <array>
#include <optional>

namespace gaitlab::host {

class GymnasiumHeuristic {
 public:
  std::array<double, 4> act(const std::array<float, 24>& s) {
    constexpr double kSpeed = 0.29;  // "Will fall forward on higher speed"
    constexpr double kSupportKneeAngle = 0.1;
    const int supporting_leg = 1 - moving_leg_;
    const size_t moving_base = 4 + 5 * static_cast<size_t>(moving_leg_);
    const size_t supporting_base = 4 + 5 * static_cast<size_t>(supporting_leg);

    std::optional<double> hip_targ[2];
    std::optional<KneeTarget> knee_targ[2];
    float hip_todo[2] = {0.0f, 0.0f};
    float knee_todo[2] = {0.0f, 0.0f};

    if (state_ == kStayOnOneLeg) {
      hip_targ[moving_leg_] = 1.1;
      knee_targ[moving_leg_] = KneeTarget::python(-0.6);
      supporting_knee_angle_ = supporting_knee_angle_.plus(0.03);
      if (s[2] > static_cast<float>(kSpeed)) supporting_knee_angle_ = supporting_knee_angle_.plus(0.03);
      supporting_knee_angle_ = supporting_knee_angle_.min_with(kSupportKneeAngle);
      knee_targ[supporting_leg] = supporting_knee_angle_;
      if (s[supporting_base + 0] < static_cast<float>(0.10)) state_ = kPutOtherDown;
    }
    if (state_ == kPutOtherDown) {
      hip_targ[moving_leg_] = +0.1;
      knee_targ[moving_leg_] = KneeTarget::python(kSupportKneeAngle);
      knee_targ[supporting_leg] = supporting_knee_angle_;
      if (s[moving_base + 4] != 0.0f) {
        state_ = kPushOff;
        supporting_knee_angle_ = KneeTarget::float32(s[moving_base + 2]).min_with(kSupportKneeAngle);
      }
    }
    if (state_ == kPushOff) {
      knee_targ[moving_leg_] = supporting_knee_angle_;
      knee_targ[supporting_leg] = KneeTarget::python(+1.0);
      if (s[supporting_base + 2] > static_cast<float>(0.88) || s[2] > static_cast<float>(1.2 * kSpeed)) {
        state_ = kStayOnOneLeg;
        moving_leg_ = 1 - moving_leg_;
      }
    }

    for (size_t leg = 0; leg < 2; ++leg) {
      const size_t base = 4 + 5 * leg;
      if (hip_targ[leg] && *hip_targ[leg] != 0.0) {
        hip_todo[leg] = 0.9f * (static_cast<float>(*hip_targ[leg]) - s[base]) - 0.25f * s[base + 1];
      }
      if (knee_targ[leg] && !knee_targ[leg]->is_zero()) {
        knee_todo[leg] = 4.0f * (knee_targ[leg]->as_float32() - s[base + 2]) - 0.25f * s[base + 3];
      }
    }
    for (size_t leg = 0; leg < 2; ++leg) {
      hip_todo[leg] -= 0.9f * (0.0f - s[0]) - 1.5f * s[1];  // PID to keep the head straight
      knee_todo[leg] -= 15.0f * s[3];                         // vertical speed, to damp oscillations
    }
    const double raw[4] = {hip_todo[0], knee_todo[0], hip_todo[1], knee_todo[1]};
    std::array<double, 4> a{};
    for (size_t j = 0; j < 4; ++j) a[j] = std::clamp(0.5 * raw[j], -1.0, 1.0);
    return a;
  }

 private:
  enum State { kStayOnOneLeg = 1, kPutOtherDown = 2, kPushOff = 3 };

  // A value that is a Python float or a numpy float32, with the arithmetic numpy 2 gives each.
  struct KneeTarget {
    double value = 0.0;
    bool is_float32 = false;
    static KneeTarget python(double v) { return {v, false}; }
    static KneeTarget float32(float v) { return {v, true}; }
    KneeTarget plus(double d) const {
      if (is_float32) return float32(static_cast<float>(value) + static_cast<float>(d));
      return python(value + d);
    }
    // Python's min(self, bound) returns self unless bound < self, compared in float32 when self is.
    KneeTarget min_with(double bound) const {
      const bool bound_smaller = is_float32 ? static_cast<float>(bound) < static_cast<float>(value) : bound < value;
      return bound_smaller ? python(bound) : *this;
    }
    float as_float32() const { return static_cast<float>(value); }
    bool is_zero() const { return value == 0.0; }
  };

  State state_ = kStayOnOneLeg;
  int moving_leg_ = 0;
  KneeTarget supporting_knee_angle_ = KneeTarget::python(0.1);
};

}  // namespace gaitlab::host
