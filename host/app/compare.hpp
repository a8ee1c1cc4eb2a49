#pragma once
// `hostd compare`: the numbers behind "which learner walks". Every (learner, seed) pair is an
// ordinary run directory; the summary reads only their log.jsonl and policy.json, so it can be
// checked (or recomputed) from the files alone.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/learn/evaluate.hpp"

namespace gaitlab::host {

// What one run's log says against a threshold on the training return.
struct RunOutcome {
  std::string learner;
  uint64_t seed = 0;
  int64_t episodes = 0;  // rollouts over the whole run (a population learner's generation counts each)
  int64_t steps = 0;
  int64_t falls = 0;
  double wall_s = 0.0;
  bool reached = false;  // some logged training return >= threshold
  int64_t episodes_to_threshold = 0;
  double wall_s_to_threshold = 0.0;
  EvalSummary eval;      // the final policy on held-out episodes
};

// Reads the totals and the first crossing of `threshold` from log.jsonl lines (as RunContext writes
// them: rollouts, falls, total_steps, wall_s, charts/episodic_return — or an older log's episode_return).
RunOutcome outcome_from_log(const std::vector<nlohmann::json>& log, double threshold);

// x with `decimals` digits after the point, as compare.md and compare.png print numbers.
std::string fixed(double x, int decimals);

// compare.md: one row per learner (mean +- std over seeds of the final evaluation, seeds that
// reached the threshold, mean episodes and wall time to it, falls per 100 episodes), then every run.
std::string compare_markdown(const std::string& task, const std::vector<std::string>& learners,
                             const std::vector<RunOutcome>& runs, int64_t budget_steps, double threshold,
                             int eval_episodes);

}  // namespace gaitlab::host
