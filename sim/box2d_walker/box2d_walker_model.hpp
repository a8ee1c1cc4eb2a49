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

namespace gaitlab::sim {

struct Box2dWalkerStepResult {
  std::array<float, 24> obs{};
  double reward = 0.0;
  bool terminated = false;    // hull touched the ground, x < 0, or the far end was reached
  bool hull_contact = false;  // the hull touched the ground (Gymnasium's game_over)
};

class Box2dWalkerModel {
 public:
  static constexpr int kObsDim = 24;
  static constexpr int kActionDim = 4;  // hip0 knee0 hip1 knee1
  static constexpr int kFps = 50;
  static constexpr double kScale = 30.0;
  static constexpr double kMotorsTorque = 80.0;
  static constexpr double kSpeedHip = 4.0;
  static constexpr double kSpeedKnee = 6.0;
  static constexpr double kLidarRange = 160.0 / kScale;
  static constexpr double kInitialRandom = 5.0;
  static constexpr double kLegDown = -8.0 / kScale;
  static constexpr double kLegW = 8.0 / kScale;
  static constexpr double kLegH = 34.0 / kScale;
  static constexpr double kViewportW = 600.0;
  static constexpr double kViewportH = 400.0;
  static constexpr double kTerrainStep = 14.0 / kScale;
  static constexpr int kTerrainLength = 200;  // in steps
  static constexpr double kTerrainHeight = kViewportH / kScale / 4.0;
  static constexpr int kTerrainGrass = 10;
  static constexpr int kTerrainStartpad = 20;
  static constexpr double kFriction = 2.5;
  static constexpr double kHipLo = -0.8, kHipHi = 1.1, kKneeLo = -1.6, kKneeHi = -0.1;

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
