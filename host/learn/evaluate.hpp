#pragma once
// Evaluation episodes of a fixed policy, and saved policies of every learner as something that
// acts: `hostd eval`, `hostd compare` and `hostd bench ars-walker` all judge a policy this way.
#include <cstdint>
#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/learn/thread_pool.hpp"

namespace gaitlab::host {

// Acts for one episode: takes one step of env from obs. May keep state (a recurrent network).
using Actor = std::function<StepResult(Env& env, const std::vector<float>& obs)>;
// A fresh Actor per episode, so stateful policies start clean and episodes can run in parallel.
using ActorFactory = std::function<Actor()>;

struct EvalSummary {
  int episodes = 0;
  int64_t steps = 0;
  double mean_return = 0.0;
  double std_return = 0.0;  // population std over the episodes
  double min_return = 0.0;
  double max_return = 0.0;
  int64_t falls = 0;        // episodes that ended in a fall
  std::vector<double> returns;
};
nlohmann::json to_json(const EvalSummary& s);  // without the per-episode returns

// Episode e runs on factory(mix_seed(seed, e)) to its end (terminated or truncated), on the pool's
// workers; the summary does not depend on how many.
EvalSummary evaluate_episodes(const EnvFactory& factory, const ActorFactory& make_actor, int episodes, uint64_t seed,
                              WorkerPool& pool);

// A policy.json of any learner ({"learner": "dqn" | "neat" | "ars" | "ddpg", ...}) as an ActorFactory
// for envs of `spec`. Throws ConfigError for an unknown learner, a malformed policy, or one whose
// inputs and outputs do not fit spec (both sizes named).
ActorFactory actor_from_policy(const nlohmann::json& policy, const EnvSpec& spec);

}  // namespace gaitlab::host
