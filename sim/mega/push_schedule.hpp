#pragma once
// The world pushing the suspended Mega biped: now and then a horizontal force on its body along its
// heading, from behind or from the front, that rises, holds and falls again — someone leaning on
// the robot, the support drifting. A policy that does not watch the accelerometer cannot tell
// which way to lean against it (host/env/mega_balance.hpp). The pushes are drawn one after the
// other from the seed, so equal seeds give equal pushes however often the model asks.
#include <cstdint>

namespace gaitlab::sim {

struct MegaPushParams {
  bool enabled = false;
  double first_s = 2.0;                       // quiet time before the first push
  double gap_min_s = 1.5, gap_max_s = 4.0;    // quiet time between pushes, uniform
  double ramp_s = 1.5;                        // the force rises (and falls) linearly over this
  double hold_min_s = 1.5, hold_max_s = 4.0;  // full force for this long, uniform
  // Peak magnitude, uniform; the sign is a coin toss. Pushes the hips can hold (sim/mega/README.md).
  double force_min_n = 1.0, force_max_n = 2.0;
};

class PushSchedule {
 public:
  PushSchedule(const MegaPushParams& params, uint64_t seed);
  // The push along the body's heading (N) at time t_s; t_s never decreases from call to call. 0 when disabled.
  double force_n(double t_s);

 private:
  struct Push {
    double start_s, hold_s, force_n;
  };
  Push draw(double start_s);
  double after(const Push& p);  // the next push's start: p's end plus a quiet gap
  double uniform(double lo, double hi);

  MegaPushParams params_;
  uint64_t counter_;
  Push current_{};
  Push next_{};
};

}  // namespace gaitlab::sim
