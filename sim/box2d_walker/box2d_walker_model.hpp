#pragma once
// Gymnasium's BipedalWalker-v3 (normal terrain), ported to C++ on Box2D 2.4.1: the same bodies,
// fixtures, joints, motors, lidar, observation, reward, terminations and reset as
// gymnasium/envs/box2d/bipedal_walker.py, with numpy's random stream for the same seed
// (numpy_random.hpp). The interface mirrors sim/walker's WalkerModel so one can replace the other.
// Differences from the reference (Box2D 2.3 vs 2.4, fresh world per reset, ...): README.md here.
//
// Threads: each model owns its b2World and contact listener, so separate models may step on
// separate threads with the serial results (tested). Box2D's process-wide state is its contact
// function table, filled once through a thread-safe static before any model steps (the .cpp says
// why), and its GJK/TOI statistics counters, which threads bump concurrently but nothing reads.
// One model must not be used by two threads at once.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/walker/bipedal_walker_constants.hpp"

namespace gaitlab::sim {

struct Box2dWalkerStepResult {
  std::array<float, 24> obs{};
  double reward = 0.0;
  bool terminated = false;    // hull touched the ground, x < 0, or the far end was reached
  bool hull_contact = false;  // the hull touched the ground (Gymnasium's game_over)
};

class Box2dWalkerModel : public BipedalWalkerConstants {
 public:
  Box2dWalkerModel();
  ~Box2dWalkerModel();
  Box2dWalkerModel(const Box2dWalkerModel&) = delete;
  Box2dWalkerModel& operator=(const Box2dWalkerModel&) = delete;

  // Gymnasium's reset(seed=seed) on a freshly made env: terrain, clouds' draws, hull and its random
  // push, legs, then one zero-action step; returns that step's observation.
  std::array<float, 24> reset(uint64_t seed);
  // Gymnasium's step: sign(a) sets each motor's speed and clip(|a|, 0, 1) its torque limit. The
  // double overload is the exact path for actions numpy holds as float64.
  Box2dWalkerStepResult step(const std::array<float, 4>& action);
  Box2dWalkerStepResult step(const std::array<double, 4>& action);

  // Box2D semantics: the hull position is the body origin; joint angle = child - parent angle.
  double hull_x() const;
  double hull_y() const;
  double hull_angle() const;
  double joint_angle(int joint) const;  // joint 0..3 = hip0 knee0 hip1 knee1, rad
  const std::vector<double>& terrain_x() const { return terrain_x_; }
  const std::vector<double>& terrain_y() const { return terrain_y_; }

 private:
  struct Box2d;
  class ContactDetector;
  void generate_terrain();
  void consume_cloud_draws();
  void create_walker();
  void require_reset(const char* what) const;

  std::unique_ptr<Box2d> box2d_;
  std::vector<double> terrain_x_, terrain_y_;
  double prev_shaping_ = 0.0;
  bool has_prev_shaping_ = false;
  bool game_over_ = false;
  bool ground_contact_[2] = {false, false};  // lower leg 0 and 1
};

}  // namespace gaitlab::sim
