#pragma once
// Smooth L1 / Huber loss: quadratic for |x| <= delta, linear beyond, so one wild TD target cannot
// blow up a step. With delta = 1 it is PyTorch's F.smooth_l1_loss, the loss seed 002 names.
#include <Eigen/Core>

namespace gaitlab::host {

// Mean over the elements of diff (prediction - target); writes d(mean loss)/d(diff) into grad.
inline float smooth_l1(const Eigen::Ref<const Eigen::VectorXf>& diff, float delta, Eigen::Ref<Eigen::VectorXf> grad) {
  const Eigen::Index n = diff.size();
  if (n == 0) return 0.0f;
  const float inv_n = 1.0f / static_cast<float>(n);
  float total = 0.0f;
  for (Eigen::Index i = 0; i < n; ++i) {
    const float x = diff(i);
    const float ax = x < 0.0f ? -x : x;
    if (ax <= delta) {
      total += 0.5f * x * x;
      grad(i) = x * inv_n;
    } else {
      total += delta * (ax - 0.5f * delta);
      grad(i) = (x < 0.0f ? -delta : delta) * inv_n;
    }
  }
  return total * inv_n;
}

}  // namespace gaitlab::host
