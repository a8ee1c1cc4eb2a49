#include "host/app/hubo_learning.hpp"

#include <algorithm>

#include "host/config/config_error.hpp"

namespace gaitlab::host {
namespace {

// Stepping in place the sagittal number is not learned: the cubic runs to x(T) = 0 at rest.
constexpr double kInPlaceFinalVelocity = 0.0;

CmacQConfig with_actions(CmacQConfig c, const std::vector<double>& grid) {
  c.actions = grid;
  return c;
}

}  // namespace

HuboLearner::HuboLearner(const std::string& task, const HuboTaskConfig& walk, const CmacQConfig& agent, uint64_t seed,
                         int confirm_trials)
    : task_(task),
      walk_(walk),
      coronal_config_(task == "hubo-step" ? agent : cmac_q_preset("seed000", "hubo-step", 0.0)),
      coronal_(with_actions(coronal_config_, walk_.sway_grid()), 2),
      convergence_(confirm_trials),
      rng_(make_rng(seed)) {
  if (task != "hubo-step" && task != "hubo-forward")
    throw ConfigError("cmac-q: task " + task + " is not hubo-step or hubo-forward");
  if (task == "hubo-step" && walk.step_length_m != 0.0) {
    throw ConfigError("task.step_length_m: " + std::to_string(walk.step_length_m) +
                      " is not 0 on hubo-step (forward steps are hubo-forward)");
  }
  if (task == "hubo-forward" && !(walk.step_length_m > 0.0)) {
    throw ConfigError("task.step_length_m: " + std::to_string(walk.step_length_m) + " is not > 0 on hubo-forward");
  }
  if (confirm_trials < 1)
    throw ConfigError("cmac-q: confirm_trials " + std::to_string(confirm_trials) + " must be >= 1");
  if (task == "hubo-forward") sagittal_.emplace(with_actions(agent, walk_.velocity_grid()), 3);
}

void HuboLearner::adopt_coronal(const nlohmann::json& coronal_checkpoint, const CmacQConfig& coronal_config) {
  if (!sagittal_) throw ConfigError("cmac-q: only hubo-forward adds a trained coronal agent (--init-from)");
  CmacPlaneAgent adopted(with_actions(coronal_config, walk_.sway_grid()), 2);
  try {
    adopted.restore(coronal_checkpoint);
  } catch (const std::exception& e) {
    throw ConfigError(std::string("--init-from: the coronal agent does not fit this task: ") + e.what());
  }
  coronal_config_ = coronal_config;
  coronal_ = std::move(adopted);
}

HuboTrialReport HuboLearner::run_trial(bool learn, const HuboWalk::TickObserver& observe) {
  HuboTrialReport report;
  HuboStates s = walk_.reset(observe);
  if (learn) {
    coronal_.begin_trial(rng_);
    if (sagittal_) sagittal_->begin_trial(rng_);
    report.explored = coronal_.explored() || (sagittal_ && sagittal_->explored());
  }
  for (;;) {
    const int sway = learn ? coronal_.decide(s.coronal, rng_) : coronal_.greedy(s.coronal);
    const int velocity = !sagittal_ ? -1 : learn ? sagittal_->decide(s.sagittal, rng_) : sagittal_->greedy(s.sagittal);
    const double vt = velocity < 0 ? kInPlaceFinalVelocity : walk_.velocity_grid()[static_cast<size_t>(velocity)];
    const double y = walk_.sway_grid()[static_cast<size_t>(sway)];
    const HuboStepReport r = walk_.step(vt, y, observe);
    if (report.steps == 0) {
      report.sway_m = y;
      report.final_velocity_mps = vt;
    } else {
      report.max_roll_deg = std::max(report.max_roll_deg, r.max_roll_deg);
      report.max_pitch_deg = std::max(report.max_pitch_deg, r.max_pitch_deg);
      report.worst_placement_m = std::max(report.worst_placement_m, r.placement_error_m);
      report.mean_placement_m += (r.placement_error_m - report.mean_placement_m) / report.steps;
      report.worst_support_slip_m = std::max(report.worst_support_slip_m, r.support_slip_m);
    }
    ++report.steps;
    const bool failed = r.failure != HuboFailure::kNone;
    if (learn) {
      // In place every failure is the coronal agent's; walking forward each plane answers for its
      // own bound. A failed trial ends both agents' episodes there.
      const double coronal_reward = sagittal_ || !failed ? r.coronal_reward : walk_.config().reward_failure;
      coronal_.learn(coronal_reward, r.next.coronal, failed);
      if (sagittal_) sagittal_->learn(r.sagittal_reward, r.next.sagittal, failed);
      report.episode_return += sagittal_ ? r.sagittal_reward : coronal_reward;
      ++total_steps_;
    }
    s = r.next;
    if (r.trial_over) {
      report.success = r.success;
      break;
    }
  }
  return report;
}

HuboTrialReport HuboLearner::train_trial(const HuboWalk::TickObserver& observe) {
  HuboTrialReport report = run_trial(true, observe);
  coronal_.end_trial(report.success);
  if (sagittal_) sagittal_->end_trial(report.success);
  report.trial = ++trials_;
  // A trained coronal agent (hubo-forward's --init-from) comes with epsilon 0 already; one that
  // learns along must get there too.
  const bool settled = coronal_.epsilon() == 0.0 && (!sagittal_ || sagittal_->epsilon() == 0.0);
  convergence_.record(trials_, report.success, settled);
  return report;
}

HuboTrialReport HuboLearner::evaluate(const HuboWalk::TickObserver& observe) { return run_trial(false, observe); }

nlohmann::json HuboLearner::checkpoint() const {
  nlohmann::json j = {{"learner", "cmac-q"},
                      {"task", task_},
                      {"coronal", coronal_.checkpoint()},
                      {"coronal_config", to_json(coronal_config_)},
                      {"convergence", convergence_.to_json()},
                      {"rng", rng_state(rng_)},
                      {"loop", {{"total_steps", total_steps_}, {"episodes", trials_}}}};
  if (sagittal_) j["sagittal"] = sagittal_->checkpoint();
  return j;
}

void HuboLearner::load_policy(const nlohmann::json& policy) {
  try {
    if (policy.at("learner") != "cmac-q" || policy.at("task") != task_) {
      throw ConfigError("a " + policy.at("learner").dump() + " policy of " + policy.at("task").dump() +
                        ", not cmac-q on " + task_);
    }
    const CmacQConfig coronal_config = cmac_q_config_from_json(policy.at("coronal_config"), coronal_config_);
    CmacPlaneAgent coronal(with_actions(coronal_config, walk_.sway_grid()), 2);
    coronal.restore(policy.at("coronal"));
    if (sagittal_) sagittal_->restore(policy.at("sagittal"));
    coronal_config_ = coronal_config;
    coronal_ = std::move(coronal);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("not a cmac-q policy of this task: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

void HuboLearner::restore(const nlohmann::json& state) {
  try {
    load_policy(state);  // the agents: a checkpoint holds what a policy does, and more
    convergence_.restore(state.at("convergence"));
    rng_restore(rng_, state.at("rng").get<std::string>());
    total_steps_ = state.at("loop").at("total_steps").get<int64_t>();
    trials_ = state.at("loop").at("episodes").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("checkpoint: not a cmac-q checkpoint of this task: ") + e.what());
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("checkpoint: ") + e.what());
  }
}

nlohmann::json HuboLearner::policy() const {
  nlohmann::json j = {{"learner", "cmac-q"},
                      {"task", task_},
                      {"coronal", coronal_.checkpoint()},
                      {"coronal_config", to_json(coronal_config_)}};
  j["coronal"]["epsilon"] = 0.0;
  if (sagittal_) {
    j["sagittal"] = sagittal_->checkpoint();
    j["sagittal"]["epsilon"] = 0.0;
  }
  return j;
}

}  // namespace gaitlab::host
