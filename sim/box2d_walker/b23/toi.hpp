#pragma once
// Box2D 2.3's continuous collision for two convex proxies: GJK distance (b2Distance, with its
// simplex cache) and the time of impact by conservative advancement on separating axes
// (b2TimeOfImpact). The walker's steps need it: its first step pulls the legs onto their joints
// and drives the feet into the ground, and without the TOI pass the feet would start the episode
// out of contact (measured in sim/box2d_walker/README.md).
#include "sim/box2d_walker/b23/math.hpp"

namespace gaitlab::sim::b23 {

struct Sweep;

struct DistanceProxy {
  const Vec2* vertices = nullptr;
  int count = 0;
  float radius = 0.0f;
};

struct ToiOutput {
  enum class State { kUnknown, kFailed, kOverlapped, kTouching, kSeparated };
  State state = State::kUnknown;
  float t = 0.0f;
};

// b2Sweep::GetTransform: the transform at fraction beta of the sweep.
Transform sweep_transform(const Sweep& sweep, float beta);

ToiOutput time_of_impact(const DistanceProxy& proxy_a, const Sweep& sweep_a, const DistanceProxy& proxy_b,
                         const Sweep& sweep_b, float t_max);

}  // namespace gaitlab::sim::b23
