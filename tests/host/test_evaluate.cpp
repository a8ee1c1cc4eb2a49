// Evaluation, the discretised walker and the compare summary: the pieces `hostd eval`, `hostd
// compare` and `hostd bench ars-walker` judge policies with.
#include <catch2/catch.hpp>

#include <cmath>

#include "host/app/compare.hpp"
#include "host/app/compare_plot.hpp"
#include "host/app/tasks.hpp"
#include "host/config/config_error.hpp"
#include "host/env/discretised_env.hpp"
#include "host/learn/ars.hpp"
#include "host/learn/evaluate.hpp"

using namespace gaitlab::host;

namespace {

// Continuous, 2 action components: reward = action[0] each step; the episode lasts 3 + seed % 5
// steps and "falls" on its last step when the seed is odd.
class ScriptedEnv : public Env {
 public:
  explicit ScriptedEnv(uint64_t seed) : length_(3 + static_cast<int>(seed % 5)), odd_(seed % 2 == 1) {}
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    t_ = 0;
    return {0.5f, -0.5f};
  }
  using Env::step;
  StepResult step(const std::vector<float>& action) override {
    last_action = action;
    ++t_;
    StepResult r;
    r.obs = {0.5f, static_cast<float>(t_)};
    r.reward = action.at(0);
    r.terminated = t_ >= length_;
    r.fell = r.terminated && odd_;
    return r;
  }
  std::vector<float> last_action;

 private:
  EnvSpec spec_{"scripted", 2, 0, 2, 10.0};
  int length_;
  bool odd_;
  int t_ = 0;
};

EnvFactory scripted_factory() {
  return [](uint64_t seed) -> std::unique_ptr<Env> { return std::make_unique<ScriptedEnv>(seed); };
}

nlohmann::json ars_policy(int obs_dim, int action_dim, double weight) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < action_dim; ++r) rows.push_back(std::vector<double>(static_cast<size_t>(obs_dim), weight));
  return {{"learner", "ars"},
          {"version", "V1"},
          {"obs_dim", obs_dim},
          {"action_dim", action_dim},
          {"weights", rows},
          {"obs_mean", std::vector<double>(static_cast<size_t>(obs_dim), 0.0)},
          {"obs_std", std::vector<double>(static_cast<size_t>(obs_dim), 1.0)}};
}

}  // namespace

TEST_CASE("a discretised env spells action indices in base `levels` over the components") {
  auto inner = std::make_unique<ScriptedEnv>(4);
  ScriptedEnv* raw = inner.get();
  DiscretisedEnv env(std::move(inner), 3);
  CHECK(env.spec().action_count == 9);
  CHECK(env.spec().action_dim == 0);
  CHECK(env.spec().obs_dim == 2);
  CHECK(env.action_of(0) == std::vector<float>{-1.0f, -1.0f});
  CHECK(env.action_of(1) == std::vector<float>{0.0f, -1.0f});
  CHECK(env.action_of(5) == std::vector<float>{1.0f, 0.0f});
  CHECK(env.action_of(8) == std::vector<float>{1.0f, 1.0f});
  CHECK_THROWS_WITH(env.action_of(9), Catch::Contains("9") && Catch::Contains("0..8"));
  CHECK_THROWS_AS(env.action_of(-1), std::out_of_range);
  env.reset();
  const StepResult r = env.step(7);  // digits 1, 2: (0, +1)
  CHECK(raw->last_action == std::vector<float>{0.0f, 1.0f});
  CHECK(r.reward == 0.0);

  CHECK_THROWS_WITH(DiscretisedEnv(std::make_unique<ScriptedEnv>(1), 1), Catch::Contains("levels 1"));
  CHECK_THROWS_WITH(DiscretisedEnv(std::make_unique<DiscretisedEnv>(std::make_unique<ScriptedEnv>(1), 3), 3),
                    Catch::Contains("already discrete"));

  // The walker DQN trains on: 81 actions, the same 24 observations.
  const auto walker = simulated_task_factory("walker", "dqn")(1);
  CHECK(walker->spec().action_count == 81);
  CHECK(walker->spec().obs_dim == 24);
  CHECK(simulated_task_factory("walker", "ars")(1)->spec().action_dim == 4);
  CHECK_THROWS_AS(simulated_task_factory("mega-balance", "dqn"), ConfigError);
}

TEST_CASE("evaluate_episodes sums each episode and does not depend on the worker count") {
  // Weight 0.25 on both observations: action[0] = clip(0.25 * (0.5 + t)).
  const ActorFactory actor = actor_from_policy(ars_policy(2, 2, 0.25), ScriptedEnv(1).spec());
  WorkerPool one(1);
  WorkerPool two(2);
  const EvalSummary a = evaluate_episodes(scripted_factory(), actor, 12, 7, one);
  const EvalSummary b = evaluate_episodes(scripted_factory(), actor, 12, 7, two);
  REQUIRE(a.episodes == 12);
  CHECK(a.returns == b.returns);
  CHECK(a.falls == b.falls);
  CHECK(a.steps == b.steps);
  CHECK(a.falls > 0);
  CHECK(a.falls < 12);
  double mean = 0.0;
  for (double r : a.returns) mean += r;
  CHECK(a.mean_return == Approx(mean / 12));
  CHECK(a.std_return > 0.0);  // episode lengths differ
  CHECK(a.min_return <= a.mean_return);
  CHECK(a.max_return >= a.mean_return);
  const EvalSummary other = evaluate_episodes(scripted_factory(), actor, 12, 8, one);
  CHECK(other.returns != a.returns);
}

TEST_CASE("actor_from_policy names the learner or the sizes that do not fit") {
  const EnvSpec spec = ScriptedEnv(1).spec();
  CHECK_THROWS_WITH(actor_from_policy({{"learner", "ppo"}}, spec), Catch::Contains("\"ppo\""));
  CHECK_THROWS_WITH(actor_from_policy(nlohmann::json::array(), spec), Catch::Contains("not a known learner"));
  CHECK_THROWS_WITH(actor_from_policy(ars_policy(3, 2, 0.1), spec),
                    Catch::Contains("3 inputs") && Catch::Contains("scripted (2 and 2)"));
  CHECK_THROWS_AS(actor_from_policy({{"learner", "ddpg"}}, spec), ConfigError);
}

TEST_CASE("a run's outcome comes from its log: totals and the first crossing of the threshold") {
  const std::vector<nlohmann::json> log = {
      {{"charts/episodic_return", 10.0}, {"rollouts", 33}, {"falls", 5}, {"total_steps", 1000}, {"wall_s", 1.0}},
      {{"charts/episodic_return", 310.0}, {"rollouts", 33}, {"falls", 2}, {"total_steps", 2000}, {"wall_s", 2.5}},
      {{"charts/episodic_return", 320.0}, {"rollouts", 33}, {"falls", 0}, {"total_steps", 3000}, {"wall_s", 4.0}},
  };
  const RunOutcome o = outcome_from_log(log, 300.0);
  CHECK(o.episodes == 99);
  CHECK(o.falls == 7);
  CHECK(o.steps == 3000);
  CHECK(o.wall_s == 4.0);
  CHECK(o.reached);
  CHECK(o.episodes_to_threshold == 66);
  CHECK(o.wall_s_to_threshold == 2.5);
  // Older logs: lines without "rollouts" count one episode each, and the return was "episode_return".
  const RunOutcome never = outcome_from_log({{{"episode_return", 1.0}}, {{"episode_return", 2.0}}}, 300.0);
  CHECK(never.episodes == 2);
  CHECK_FALSE(never.reached);
  const RunOutcome old = outcome_from_log({{{"episode_return", 1.0}}, {{"episode_return", 301.0}}}, 300.0);
  CHECK(old.reached);
  CHECK(old.episodes_to_threshold == 2);

  RunOutcome a = o;
  a.learner = "ars";
  a.seed = 1;
  a.eval.mean_return = 300.0;
  a.eval.episodes = 20;
  RunOutcome b = never;
  b.learner = "ars";
  b.seed = 2;
  b.eval.mean_return = 100.0;
  b.eval.episodes = 20;
  const std::string md = compare_markdown("walker", {"ars"}, {a, b}, 5000, 300.0, 20);
  CHECK_THAT(md, Catch::Contains("| ars | 200.0 ± 100.0 | 1/2 | 66 | 2.5 | 6.9 |"));  // 7 falls in 101 episodes
  CHECK_THAT(md, Catch::Contains("| ars | 2 | 100.0 ± 0.0 | 0/20 | 2 |"));
}

TEST_CASE("compare.png's band: the mean, min and max over seeds of each seed's smoothed return") {
  // Seed A logs every 10 steps, seed B once (a NEAT-like learner); x runs to 100.
  Series a, b;
  for (int x = 10; x <= 100; x += 10) a.emplace_back(x, x);  // return = x
  b.emplace_back(50.0, -50.0);
  const std::vector<BandPoint> band = seed_band({a, b}, 10, 0.25);  // x = 10, 20, ..., 100; window 25
  REQUIRE(band.size() == 10);
  // At x = 10..40 only seed A has logged: its mean over (x - 25, x].
  CHECK(band[0].x == 10.0);
  CHECK(band[0].mean == 10.0);
  CHECK(band[2].mean == Approx((10.0 + 20.0 + 30.0) / 3));
  CHECK(band[2].lo == band[2].hi);
  // From x = 50 seed B counts, and holds its one return once its window has passed.
  CHECK(band[4].mean == Approx(((30.0 + 40.0 + 50.0) / 3 - 50.0) / 2));
  CHECK(band[9].lo == -50.0);
  CHECK(band[9].hi == Approx((80.0 + 90.0 + 100.0) / 3));
  CHECK(band[9].mean == Approx((90.0 - 50.0) / 2));
  CHECK(seed_band({}, 10, 0.25).empty());
  CHECK(seed_band({Series{}}, 10, 0.25).empty());

  const Series by_steps = series_from_log({{{"total_steps", 100}, {"wall_s", 1.5}, {"charts/episodic_return", 7.0}}}, false);
  const Series by_wall = series_from_log({{{"total_steps", 100}, {"wall_s", 1.5}, {"charts/episodic_return", 7.0}}}, true);
  CHECK(by_steps == Series{{100.0, 7.0}});
  CHECK(by_wall == Series{{1.5, 7.0}});
}
