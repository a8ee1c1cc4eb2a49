#pragma once
// The PD "hold the pose" controller both walkers are measured with (issue 12 ran it on Gymnasium
// too): hips to 0 and levelling the hull, knees to -0.1 (observation 0.9) damping the bounce; each
// command halved and clipped to [-1, 1].
#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

namespace gaitlab::host {

template <class Observation>  // 24 Gymnasium-layout observations: std::vector<float> or std::array
std::array<double, 4> hold_pose_action(const Observation& s) {
  std::array<double, 4> a{};
  for (size_t side = 0; side < 2; ++side) {
    const size_t b = 4 + 5 * side;
    const double hip = 2.0 * (0.0 - s[b]) - 0.25 * s[b + 1] + 3.0 * s[0] + 3.0 * s[1];
    const double knee = 4.0 * (0.9 - s[b + 2]) - 0.25 * s[b + 3] - 15.0 * s[3];
    a[2 * side] = std::clamp(0.5 * hip, -1.0, 1.0);
    a[2 * side + 1] = std::clamp(0.5 * knee, -1.0, 1.0);
  }
  return a;
}

// The same as an Env action.
inline std::vector<float> hold_pose(const std::vector<float>& s) {
  const auto a = hold_pose_action(s);
  return {a.begin(), a.end()};
}

}  // namespace gaitlab::host
