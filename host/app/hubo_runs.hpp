#pragma once
// hostd's HUBO runs (docs/hubo-runs.md): `hostd train --learner cmac-q` on hubo-step and
// hubo-forward, the evaluation episodes with their trajectory files, trials.csv and seed 000's
// figures, and `hostd bench hubo-trials`. The learning itself is hubo_learning.hpp.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "host/app/hubo_learning.hpp"
#include "host/app/train_config.hpp"
#include "host/learn/learner.hpp"
#include "host/run/run_dir.hpp"

namespace gaitlab::host {

// Writes one evaluation episode, row by row (docs/hubo-runs.md), as HuboWalk's tick observer.
// The file is written to <path>.tmp and renamed by finish(): a crash never leaves a torn one.
class TrajectoryWriter {
 public:
  TrajectoryWriter(const std::filesystem::path& path, const HuboWalk& walk, const std::string& task);
  void operator()(const sim::HumanoidModel& model, const sim::gait::PatternSample& reference, int step);
  HuboWalk::TickObserver observer() {
    return [this](const sim::HumanoidModel& m, const sim::gait::PatternSample& p, int step) { (*this)(m, p, step); };
  }
  void finish();  // throws std::runtime_error naming the file when it could not be written

 private:
  std::filesystem::path path_, tmp_;
  std::ofstream out_;
  int every_;
  int64_t ticks_ = 0;
};

// `resume_from`: a checkpoint to continue from, or {"init_coronal": .., "coronal_config": ..}
// from init_hubo_checkpoint for a new hubo-forward run.
void train_hubo(const TrainConfig& config, uint64_t seed, TrainContext& ctx, const nlohmann::json* resume_from);

// --init-from for cmac-q: the coronal agent of a finished hubo-step run. Throws ConfigError naming
// the run when it is not one.
nlohmann::json init_hubo_checkpoint(const std::filesystem::path& from, const TrainConfig& config);

struct HuboRunSummary {
  int trials = 0;
  bool converged = false;
  int converged_at = 0;
  int eval_episodes = 0;
  std::vector<HuboTrialReport> evaluations;
  std::string figures_error;  // empty when the figures were drawn
};

// After training: the run's checkpoint walks task.eval_episodes greedy trials into
// trajectories/eval-<k>.csv; trials.csv is written from log.jsonl; figures/ from both.
HuboRunSummary finish_hubo_run(const RunDir& run, const TrainConfig& config, uint64_t seed, FILE* progress);

// `hostd eval --policy runs/<id>/policy.json` of a cmac-q run: `episodes` greedy trials (the
// robot is deterministic: they differ only if the config does). {"task","learner","episodes",
// "walked","steps":[..],"max_abs_roll_deg":[..],"max_abs_pitch_deg":[..],"sway_m":[..],
// "final_velocity_mps":[..]}.
nlohmann::json evaluate_hubo_policy(const nlohmann::json& policy, const TrainConfig& config, int episodes);

// `hostd bench hubo-trials --task hubo-step|hubo-forward [--step-length L] --seeds N`: seed 000's
// learning from scratch for seeds 1..N with the "seed000" presets. On hubo-forward each seed's
// coronal agent is first trained in place (the same seed), then the sagittal agent is added on
// top; the trials counted are the forward ones. A seed that does not converge counts max_trials.
// {"bench":"hubo-trials","task","step_length_m","seeds","converged","trials_to_converge":[..],
// "trials_median","trials_worst","converged_sway":[..],"converged_final_velocity":[..],
// "max_abs_roll_deg_after":[..],"max_abs_pitch_deg_after":[..],"placement_error_m":[..] (the worst
// step's |step made - L| at touch-down),"placement_error_mean_m":[..],"support_slip_m":[..] (the
// most a support foot moved in a double support),
// "greedy_steps":[..],"greedy_walked_all":N,"wall_s"}: the posture and placement figures are the
// greedy policy's, walked once more after convergence, from its second step on.
nlohmann::json bench_hubo_trials(const std::string& task, double step_length_m, int seeds, int max_trials,
                                 FILE* progress);

}  // namespace gaitlab::host
