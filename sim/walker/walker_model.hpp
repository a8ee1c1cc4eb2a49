#pragma once
// A planar ODE model of Gymnasium's BipedalWalker-v3, normal terrain
// (gymnasium/envs/box2d/bipedal_walker.py; constants in SPEC.md §6), and an easier one: task
// `walker-ode` (README.md here has the measurements; `walker` is the Box2D port, sim/box2d_walker).
// Box2D world units are kept: metres = pixels / kScale, gravity -10, x forward, y up; the model
// lives in the z = 0 plane.
//
// Masses: Box2D gives a 2-D fixture mass = area * density. ODE bodies are 3-D, so each body gets
// its Box2D mass and its Box2D planar moment of inertia set directly (dMassSetParameters); the
// geoms get a thickness (kDepth) for collision only, so the thickness does not change any mass.
//
// Threads: each WalkerModel owns its ODE world, contact group and geoms (no shared space), and
// reset()/step() allocate ODE's per-thread collider data for the calling thread on first use
// (dInitODE2 once per process, dAllocateODEDataForThread once per thread). Separate walkers may
// step in parallel on separate threads with the same results as serially (tested); one walker must
// not be used by two threads at the same time.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/walker/bipedal_walker_constants.hpp"

namespace gaitlab::sim {

struct WalkerConfig {
  int substeps = 4;              // ODE steps per 50 Hz control step (dt = 1 / (50 * substeps))
};

struct WalkerStepResult {
  std::array<float, 24> obs{};
  double reward = 0.0;
  bool terminated = false;   // hull touched the ground, x < 0, or the far end was reached
  bool hull_contact = false; // the hull touched the ground (a fall)
};

class WalkerModel : public BipedalWalkerConstants {
 public:
  explicit WalkerModel(const WalkerConfig& config = {});
  ~WalkerModel();
  WalkerModel(const WalkerModel&) = delete;
  WalkerModel& operator=(const WalkerModel&) = delete;

  // Initialises ODE and its per-thread collision data for the calling thread (idempotent, cheap).
  static void prepare_thread();

  // New terrain and walker from the seed, the random horizontal push, then one zero-action step
  // (as Gymnasium's reset does); returns that step's observation.
  std::array<float, 24> reset(uint64_t seed);
  // Each action component is clipped to [-1, 1]: its sign sets the motor speed, |a| the torque limit.
  WalkerStepResult step(const std::array<float, 4>& action);

  // Introspection (Box2D semantics: hull position is the body origin, not the centre of mass).
  double hull_x() const;
  double hull_y() const;
  double hull_angle() const;
  double joint_angle(int joint) const;  // joint 0..3: child angle - parent angle, rad
  // Largest deviation from the plane over all bodies: |z|, |vz|, |wx|, |wy| and the out-of-plane
  // tilt (1 - R_zz) - all zero for a perfectly planar model.
  double off_plane_error() const;
  const std::vector<double>& terrain_x() const { return terrain_x_; }
  const std::vector<double>& terrain_y() const { return terrain_y_; }

 private:
  struct Ode;
  void build(uint64_t seed);
  void generate_terrain(uint64_t& rng_state);
  void physics_step(double dt, bool push);
  void reproject();
  std::array<float, 24> observe();

  WalkerConfig config_;
  std::unique_ptr<Ode> ode_;
  std::vector<double> terrain_x_, terrain_y_;
  double push_force_ = 0.0;
  int push_pending_steps_ = 0;
  double prev_shaping_ = 0.0;
  bool has_prev_shaping_ = false;
  bool game_over_ = false;
  bool ground_contact_[2] = {false, false};
};

}  // namespace gaitlab::sim
