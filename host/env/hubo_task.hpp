#pragma once
// Seed 000's learning problems on HUBO (sim/humanoid): one step of the walk is one decision.
//
// HuboWalk walks HUBO step by step with the seed's pattern: each step takes the two numbers the
// learners pick, the cubic's final velocity (sagittal) and the sway amplitude (coronal), and
// reports what each plane's agent learns from:
//   - coronal: the state (y, ydot) of the torso relative to the next support foot, mirrored so
//     that both feet read alike; reward 0 while the torso's roll stays inside +-roll_bound_deg,
//     reward_failure (the seed's R) when it leaves it.
//   - sagittal: the state (x, xdot, xddot) of the centre of mass relative to the next support
//     foot (the seed's Table 2); reward reward_fall on a fall (the torso's pitch beyond
//     pitch_bound_deg or the torso on the ground), otherwise 1 - max |pitch| / pitch_bound_deg:
//     positive, larger the more upright the torso stayed (the seed's Table 4).
// A failure of either kind ends the trial; steps_per_trial steps without one make it a success.
// Each failure is blamed on the plane whose bound was crossed first. A trial starts from a fresh
// robot, lowered into the walking posture. Task `hubo-step` is step_length_m 0 (stepping in place,
// the sagittal number fixed at 0); `hubo-forward` is 0.15 or 0.20 m steps.
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "host/env/hubo_task_config.hpp"

namespace gaitlab::sim {
class HumanoidModel;
class WalkingController;
struct HumanoidDescription;
namespace gait {
struct PatternSample;
}
}  // namespace gaitlab::sim

namespace gaitlab::host {

inline constexpr double kRadToDeg = 180.0 / M_PI;  // the reports and trajectories give angles in degrees

struct HuboStates {
  std::vector<double> coronal;   // y, ydot
  std::vector<double> sagittal;  // x, xdot, xddot
};

enum class HuboFailure { kNone, kRoll, kFall };

struct HuboStepReport {
  HuboStates next;                                 // the next decision's states
  double max_roll_deg = 0.0, max_pitch_deg = 0.0;  // this step's largest |roll|, |pitch|
  HuboFailure failure = HuboFailure::kNone;        // the first bound this step crossed
  double coronal_reward = 0.0, sagittal_reward = 0.0;
  // |the step the feet made - L|, sole to sole, as the swing foot touches down...
  double placement_error_m = 0.0;
  // ...and how far the support foot slid (or hopped) from then to the end of the double support.
  double support_slip_m = 0.0;
  bool trial_over = false;  // failed, or the last step of the trial
  bool success = false;     // the trial's last step, without a failure
};

class HuboWalk {
 public:
  // Called after every physics tick with the pattern's sample and the step (0 while settling).
  using TickObserver = std::function<void(const sim::HumanoidModel&, const sim::gait::PatternSample&, int step)>;

  // Loads HUBO's description (sim/humanoid/models/hubo.urdf). Throws std::invalid_argument naming
  // a bad config value.
  explicit HuboWalk(const HuboTaskConfig& config = {});
  ~HuboWalk();

  HuboStates reset(const TickObserver& observe = {});
  // One walking step; throws std::logic_error before reset() or after the trial ended.
  HuboStepReport step(double final_velocity, double sway, const TickObserver& observe = {});

  const HuboTaskConfig& config() const { return config_; }
  const std::vector<double>& sway_grid() const { return sways_; }
  const std::vector<double>& velocity_grid() const { return velocities_; }
  const sim::HumanoidModel& model() const { return *model_; }
  const sim::HumanoidDescription& description() const { return *description_; }
  int steps() const { return steps_; }

 private:
  HuboStates observe() const;
  int next_support() const;  // the side (0 left, 1 right) the next step stands on
  sim::WalkingController& controller() { return *controller_; }

  HuboTaskConfig config_;
  std::vector<double> sways_, velocities_;
  std::unique_ptr<sim::HumanoidDescription> description_;
  std::unique_ptr<sim::HumanoidModel> model_;
  std::unique_ptr<sim::WalkingController> controller_;
  int steps_ = 0;
  bool running_ = false;
  double com_velocity_x_ = 0.0, com_acceleration_x_ = 0.0;  // smoothed, for the sagittal state
};

}  // namespace gaitlab::host
