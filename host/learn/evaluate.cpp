#include "host/learn/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "host/config/config_error.hpp"
#include "host/learn/ars.hpp"
#include "host/learn/ddpg.hpp"
#include "host/learn/dqn.hpp"
#include "host/learn/neat.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

nlohmann::json to_json(const EvalSummary& s) {
  return {{"episodes", s.episodes},       {"steps", s.steps},           {"mean_return", s.mean_return},
          {"std_return", s.std_return},   {"min_return", s.min_return}, {"max_return", s.max_return},
          {"falls", s.falls}};
}

namespace {

struct Episode {
  double episode_return = 0.0;
  int64_t steps = 0;
  bool fell = false;
};

}  // namespace

EvalSummary evaluate_episodes(const EnvFactory& factory, const ActorFactory& make_actor, int episodes, uint64_t seed,
                              WorkerPool& pool) {
  const std::vector<Episode> runs = pool.map(static_cast<size_t>(std::max(0, episodes)), [&](size_t e) {
    std::unique_ptr<Env> env = factory(mix_seed(seed, e));
    Actor act = make_actor();
    Episode ep;
    std::vector<float> obs = env->reset();
    while (true) {
      StepResult r = act(*env, obs);
      ++ep.steps;
      ep.episode_return += r.reward;
      ep.fell = ep.fell || r.fell;
      if (r.terminated || r.truncated) break;
      obs = std::move(r.obs);
    }
    return ep;
  });
  EvalSummary s;
  s.episodes = static_cast<int>(runs.size());
  if (runs.empty()) return s;
  s.min_return = s.max_return = runs.front().episode_return;
  for (const Episode& ep : runs) {
    s.returns.push_back(ep.episode_return);
    s.steps += ep.steps;
    s.falls += ep.fell ? 1 : 0;
    s.mean_return += ep.episode_return;
    s.min_return = std::min(s.min_return, ep.episode_return);
    s.max_return = std::max(s.max_return, ep.episode_return);
  }
  s.mean_return /= static_cast<double>(runs.size());
  double sq = 0.0;
  for (double r : s.returns) sq += (r - s.mean_return) * (r - s.mean_return);
  s.std_return = std::sqrt(sq / static_cast<double>(runs.size()));
  return s;
}

namespace {

void check_fit(const std::string& learner, int obs_dim, int outputs, const char* what, const EnvSpec& spec,
               int spec_outputs) {
  if (obs_dim != spec.obs_dim || outputs != spec_outputs) {
    throw ConfigError("policy: a " + learner + " policy of " + std::to_string(obs_dim) + " inputs and " +
                      std::to_string(outputs) + " " + what + " does not fit task " + spec.name + " (" +
                      std::to_string(spec.obs_dim) + " and " + std::to_string(spec_outputs) + ")");
  }
}

}  // namespace

ActorFactory actor_from_policy(const nlohmann::json& policy, const EnvSpec& spec) {
  const std::string learner = policy.is_object() ? policy.value("learner", "") : "";
  const bool continuous = spec.action_dim > 0;
  if (learner == "dqn") {
    auto p = std::make_shared<const DqnPolicy>(policy);
    check_fit(learner, p->obs_dim(), p->action_count(), "actions", spec, spec.action_count);
    // DqnPolicy keeps a scratch workspace: every episode gets its own copy.
    return [p] {
      return [q = *p](Env& env, const std::vector<float>& obs) { return env.step(q.act(obs)); };
    };
  }
  if (learner == "ddpg") {
    auto p = std::make_shared<const DdpgPolicy>(policy);
    check_fit(learner, p->obs_dim(), p->action_dim(), "action components", spec, spec.action_dim);
    return [p] {
      return [q = *p](Env& env, const std::vector<float>& obs) { return env.step(q.act(obs)); };
    };
  }
  if (learner == "ars") {
    auto p = std::make_shared<const ArsPolicy>(policy);
    check_fit(learner, p->obs_dim(), p->action_dim(), "action components", spec, spec.action_dim);
    return [p] {
      return [p](Env& env, const std::vector<float>& obs) { return env.step(p->act(obs)); };
    };
  }
  if (learner == "neat") {
    const NeatNetwork prototype = NeatNetwork::from_policy(policy);
    check_fit(learner, prototype.input_count(), prototype.output_count(), "outputs", spec,
              continuous ? spec.action_dim : spec.action_count);
    return [prototype] {
      return [net = prototype](Env& env, const std::vector<float>& obs) mutable { return neat_step(net, env, obs); };
    };
  }
  throw ConfigError("policy.learner: \"" + learner + "\" is not a known learner (known: dqn, neat, ars, ddpg)");
}

}  // namespace gaitlab::host
