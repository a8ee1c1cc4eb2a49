#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <set>

#include "host/learn/bench.hpp"
#include "host/learn/dqn.hpp"
#include "tests/learn/through_storage.hpp"

using namespace gaitlab::host;

namespace {

// Contextual bandit, one step per episode: in state 0 action 1 pays 1, in state 1 action 0 pays 1,
// anything else pays 0. The state cycles 0, 1, 0, ... so the env is deterministic; observations
// are one-hot.
class TwoStateBandit : public Env {
 public:
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    state_ = static_cast<int>(episode_++ % 2);
    return obs_of(state_);
  }
  StepResult step(int action) override {
    StepResult r;
    r.obs = obs_of(1 - state_);
    r.reward = (action == 1 - state_) ? 1.0 : 0.0;
    r.fell = r.reward == 0.0;
    r.terminated = true;
    return r;
  }
  static std::vector<float> obs_of(int state) { return state == 0 ? std::vector<float>{1, 0} : std::vector<float>{0, 1}; }

 private:
  EnvSpec spec_{"two-state-bandit", 2, 2};
  int state_ = 0;
  int64_t episode_ = 0;
};

// Chain 0 -> 1 -> 2 -> goal: action 1 steps right (reward 1 on reaching the goal), action 0 ends
// the episode with nothing. Only bootstrapping through gamma makes "right" worth more in state 0.
class Chain : public Env {
 public:
  static constexpr int kLength = 3;
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    pos_ = 0;
    return obs_of(pos_);
  }
  StepResult step(int action) override {
    StepResult r;
    if (action == 0) {
      r.terminated = true;
    } else if (++pos_ == kLength) {
      r.reward = 1.0;
      r.terminated = true;
    }
    r.obs = obs_of(pos_ < kLength ? pos_ : 0);
    return r;
  }
  static std::vector<float> obs_of(int pos) {
    std::vector<float> o(kLength, 0.0f);
    o[static_cast<size_t>(pos)] = 1.0f;
    return o;
  }

 private:
  EnvSpec spec_{"chain", kLength, 2};
  int pos_ = 0;
};

// Scripted rewards over fixed-length episodes, to check the loop's bookkeeping.
class ScriptedEnv : public Env {
 public:
  explicit ScriptedEnv(int episode_length) : length_(episode_length) {}
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    t_ = 0;
    return {0.0f};
  }
  StepResult step(int) override {
    ++t_;
    ++total_;
    StepResult r;
    r.obs = {static_cast<float>(t_) / length_};
    r.reward = static_cast<double>(total_ % 7) - 3.0;  // varied, known from total_
    r.fell = total_ % 3 == 0;
    r.truncated = t_ == length_;
    return r;
  }
  int64_t total() const { return total_; }

 private:
  EnvSpec spec_{"scripted", 1, 3};
  int length_;
  int t_ = 0;
  int64_t total_ = 0;
};

class FakeContext : public TrainContext {
 public:
  int64_t max_steps = -1;
  int64_t max_episodes = -1;
  std::vector<EpisodeStats> episodes;
  std::vector<nlohmann::json> checkpoints;
  nlohmann::json policy;

  bool should_stop(int64_t total_steps, int64_t done_episodes) const override {
    return (max_steps >= 0 && total_steps >= max_steps) || (max_episodes >= 0 && done_episodes >= max_episodes);
  }
  void on_episode(const EpisodeStats& stats) override { episodes.push_back(stats); }
  void save_checkpoint(const nlohmann::json& state) override { checkpoints.push_back(state); }
  void save_policy(const nlohmann::json& p) override { policy = p; }
};

DqnConfig small_config() {
  DqnConfig c = dqn_preset("modern");
  c.hidden = {16};
  c.learning_rate = 1e-2;
  c.gamma = 0.0;  // a bandit: no bootstrapping needed
  c.epsilon_decay_steps = 300;
  c.batch_size = 32;
  c.buffer_size = 500;
  c.learning_starts = 32;
  c.train_every = 1;
  c.target_update_every = 20;
  c.checkpoint_every_episodes = 100;
  return c;
}

// Drives an agent through the bandit by hand, recording actions and losses.
struct Trace {
  std::vector<int> actions;
  std::vector<float> losses;
};
Trace drive(Dqn& agent, TwoStateBandit& env, int steps) {
  Trace t;
  for (int i = 0; i < steps; ++i) {
    const std::vector<float> obs = env.reset();
    const int a = agent.act(obs);
    const StepResult r = env.step(a);
    t.actions.push_back(a);
    if (const auto loss = agent.observe(obs, a, r.reward, r.obs, r.terminated)) t.losses.push_back(*loss);
  }
  return t;
}

}  // namespace

TEST_CASE("dqn learns the paying action of each bandit state", "[dqn]") {
  for (const std::string exploration : {"epsilon_greedy", "softmax"}) {
    DqnConfig c = small_config();
    c.exploration = exploration;
    // Initial Q gaps are about 1; T = 1 keeps both actions sampled until the gap is learned (at the
    // seed's T = 700 softmax is practically greedy and can lock onto a bad first guess).
    c.temperature = 1.0;
    c.reward_window = 200;
    for (uint64_t seed : {7, 8, 9}) {
    TwoStateBandit env;
    FakeContext ctx;
    ctx.max_steps = 800;
    train_dqn(env, c, seed, ctx);
    INFO(exploration << " seed " << seed);
    REQUIRE_FALSE(ctx.policy.is_null());
    CHECK(Dqn::policy_act(ctx.policy, TwoStateBandit::obs_of(0)) == 1);
    CHECK(Dqn::policy_act(ctx.policy, TwoStateBandit::obs_of(1)) == 0);
    // The last 200 rewards beat chance (0.5): eps-greedy ends at eps 0.05 (expect ~0.97); softmax at
    // T = 1 with a Q gap of 1 picks the paying action with p = e/(1+e) = 0.73.
    CHECK(ctx.episodes.back().reward_window > (exploration == "softmax" ? 0.62 : 0.85));
    CHECK(ctx.episodes.back().extra.contains("losses/td_loss"));
    CHECK(ctx.episodes.back().total_episodes == static_cast<int64_t>(ctx.episodes.size()));
    }
  }
}

TEST_CASE("dqn propagates a delayed reward back along a chain", "[dqn]") {
  for (uint64_t seed : {1, 2, 3}) {
    DqnConfig c = small_config();
    c.gamma = 0.9;
    Chain env;
    FakeContext ctx;
    ctx.max_steps = 1500;
    train_dqn(env, c, seed, ctx);
    INFO("seed " << seed);
    const DqnPolicy policy(ctx.policy);
    for (int pos = 0; pos < Chain::kLength; ++pos) CHECK(policy.act(Chain::obs_of(pos)) == 1);
  }
}

TEST_CASE("dqn with the same seed makes the same actions and losses", "[dqn]") {
  const DqnConfig c = small_config();
  Dqn a(c, 2, 2, 11);
  Dqn b(c, 2, 2, 11);
  Dqn other(c, 2, 2, 12);
  TwoStateBandit ea, eb, eo;
  const Trace ta = drive(a, ea, 200);
  const Trace tb = drive(b, eb, 200);
  const Trace to = drive(other, eo, 200);
  REQUIRE(ta.losses.size() > 100);
  CHECK(ta.actions == tb.actions);
  CHECK(ta.losses == tb.losses);
  CHECK(ta.losses != to.losses);
}

TEST_CASE("dqn restored from a checkpoint continues exactly like the uninterrupted run", "[dqn]") {
  for (const std::string exploration : {"epsilon_greedy", "softmax"}) {
    DqnConfig c = small_config();
    c.exploration = exploration;
    Dqn original(c, 2, 2, 21);
    TwoStateBandit env;
    drive(original, env, 150);
    const nlohmann::json saved = gaitlab::test::through_storage(original.checkpoint());
    TwoStateBandit env_copy = env;

    Dqn resumed(c, 2, 2, 999);  // a different seed: everything must come from the checkpoint
    resumed.restore(saved);
    INFO(exploration);
    CHECK(resumed.steps() == original.steps());
    const Trace next_original = drive(original, env, 100);
    const Trace next_resumed = drive(resumed, env_copy, 100);
    REQUIRE(next_original.losses.size() == 100);
    CHECK(next_original.actions == next_resumed.actions);
    CHECK(next_original.losses == next_resumed.losses);
  }
}

TEST_CASE("train_dqn resumed from its checkpoint ends where one long run ends", "[dqn]") {
  const DqnConfig c = small_config();
  TwoStateBandit env_long;
  FakeContext long_run;
  long_run.max_episodes = 300;
  train_dqn(env_long, c, 5, long_run);

  TwoStateBandit env_split;
  FakeContext first;
  first.max_episodes = 120;
  train_dqn(env_split, c, 5, first);
  REQUIRE_FALSE(first.checkpoints.empty());
  const nlohmann::json saved = gaitlab::test::through_storage(first.checkpoints.back());
  FakeContext second;
  second.max_episodes = 300;
  train_dqn(env_split, c, 5, second, &saved);

  REQUIRE(second.episodes.size() == 180);
  CHECK(second.episodes.front().episode == 120);
  CHECK(second.episodes.back().total_steps == long_run.episodes.back().total_steps);
  CHECK(second.episodes.back().reward_window == long_run.episodes.back().reward_window);
  CHECK(second.policy == long_run.policy);
}

TEST_CASE("train_dqn reports returns, falls and the cross-episode reward window", "[dqn]") {
  DqnConfig c = small_config();
  c.reward_window = 25;
  c.checkpoint_every_episodes = 2;
  ScriptedEnv env(10);
  FakeContext ctx;
  ctx.max_steps = 55;  // five full episodes, then the budget ends the sixth midway
  train_dqn(env, c, 3, ctx);

  REQUIRE(ctx.episodes.size() == 5);
  std::vector<double> rewards;
  for (int64_t s = 1; s <= env.total(); ++s) rewards.push_back(static_cast<double>(s % 7) - 3.0);
  for (size_t e = 0; e < ctx.episodes.size(); ++e) {
    const EpisodeStats& st = ctx.episodes[e];
    CHECK(st.episode == static_cast<int64_t>(e));
    CHECK(st.steps == 10);
    CHECK(st.total_steps == static_cast<int64_t>(10 * (e + 1)));
    double ret = 0.0;
    int64_t falls = 0;
    for (size_t s = 10 * e; s < 10 * (e + 1); ++s) {
      ret += rewards[s];
      falls += (s + 1) % 3 == 0;
    }
    CHECK(st.episode_return == Approx(ret));
    CHECK(st.falls == falls);
    const size_t end = 10 * (e + 1);
    const size_t begin = end > 25 ? end - 25 : 0;
    double sum = 0.0;
    for (size_t s = begin; s < end; ++s) sum += rewards[s];
    CHECK(st.reward_window == Approx(sum / static_cast<double>(end - begin)));
  }
  // Every 2 episodes (2, 4) plus the final one.
  CHECK(ctx.checkpoints.size() == 3);
  CHECK(ctx.checkpoints.back().at("loop").at("total_steps") == 55);
  CHECK(ctx.policy.at("learner") == "dqn");
}

TEST_CASE("policy json reproduces act_greedy", "[dqn]") {
  Dqn agent(dqn_preset("seed002"), 6, 12, 4);
  TwoStateBandit unused;
  Rng rng = make_rng(8);
  // Train a little so the network is not just its initialisation.
  for (int i = 0; i < 300; ++i) {
    std::vector<float> obs(6);
    for (auto& v : obs) v = static_cast<float>(4.0 * uniform01(rng) - 2.0);
    const int a = agent.act(obs);
    agent.observe(obs, a, uniform01(rng), obs, false);
  }
  REQUIRE(agent.updates() > 0);
  const nlohmann::json policy = nlohmann::json::parse(agent.policy().dump());
  CHECK(policy.at("obs_dim") == 6);
  CHECK(policy.at("actions") == 12);
  std::set<int> distinct;
  for (int i = 0; i < 200; ++i) {
    std::vector<float> obs(6);
    for (auto& v : obs) v = static_cast<float>(4.0 * uniform01(rng) - 2.0);
    const int greedy = agent.act_greedy(obs);
    distinct.insert(greedy);
    REQUIRE(Dqn::policy_act(policy, obs) == greedy);
  }
  CHECK(distinct.size() > 1);  // the comparison covered more than one answer

  const DqnPolicy parsed(policy);
  CHECK(parsed.obs_dim() == 6);
  CHECK(parsed.action_count() == 12);
  const std::vector<float> obs{0.3f, -1.0f, 1.2f, -0.3f, 1.0f, -1.2f};
  CHECK(parsed.act(obs) == agent.act_greedy(obs));
  CHECK_THROWS_WITH(DqnPolicy(nlohmann::json{{"learner", "neat"}}), Catch::Contains("not a dqn policy"));
  CHECK_THROWS_WITH(parsed.act({1.0f}), Catch::Contains("1 values"));
}

TEST_CASE("softmax exploration with a large temperature is nearly greedy", "[dqn]") {
  DqnConfig c = dqn_preset("seed002");
  c.temperature = 1e6;
  Dqn agent(c, 6, 12, 13);
  const std::vector<float> obs{1.0f, 0.0f, 0.1f, -1.0f, 0.0f, -0.1f};
  const int greedy = agent.act_greedy(obs);
  for (int i = 0; i < 50; ++i) CHECK(agent.act(obs) == greedy);

  c.temperature = 1e-6;  // flat distribution: every action shows up
  Dqn flat(c, 6, 12, 13);
  std::set<int> seen;
  for (int i = 0; i < 600; ++i) seen.insert(flat.act(obs));
  CHECK(seen.size() == 12);
}

TEST_CASE("ez-greedy exploration holds a random action for several steps", "[dqn]") {
  DqnConfig c = dqn_preset("modern");
  c.epsilon_start = c.epsilon_end = 1.0;  // every step explores
  const std::vector<float> obs{1.0f, 0.0f, 0.1f, -1.0f, 0.0f, -0.1f};
  auto changes = [&](int repeat_max) {
    c.epsilon_repeat_max = repeat_max;
    Dqn agent(c, 6, 12, 21);
    int changed = 0;
    int last = agent.act(obs);
    for (int i = 0; i < 1200; ++i) {
      const int a = agent.act(obs);
      changed += a != last;
      last = a;
    }
    return changed;
  };
  const int one_step = changes(1);
  const int held = changes(10);
  CHECK(one_step > 1000);  // 11 of 12 draws differ from the last
  // P(n) ~ 1/n^2 up to 10 holds a draw for about 1.9 steps on average.
  CHECK(held < one_step * 2 / 3);
  CHECK(held > one_step / 4);
}

TEST_CASE("n-step transitions sum the discounted rewards; a termination flushes them, a truncation drops them",
          "[dqn]") {
  DqnConfig c = dqn_preset("seed002");
  c.n_step = 3;
  c.gamma = 0.5;
  c.learning_starts = 1000;  // store only, no updates
  Dqn agent(c, 2, 2, 5);
  const std::vector<float> obs{1.0f, 0.0f};
  agent.observe(obs, 0, 1.0, obs, false);
  agent.observe(obs, 1, 2.0, obs, false);
  CHECK(agent.replay().size() == 0);  // two of the three rewards are in
  agent.observe(obs, 1, 4.0, obs, false);
  REQUIRE(agent.replay().size() == 1);
  CHECK(agent.replay().action_at(0) == 0);
  CHECK(agent.replay().reward_at(0) == Approx(1.0 + 0.5 * 2.0 + 0.25 * 4.0));
  agent.observe(obs, 0, 8.0, obs, true);  // terminates: the three pending are stored, to the end
  REQUIRE(agent.replay().size() == 4);
  CHECK(agent.replay().reward_at(1) == Approx(2.0 + 0.5 * 4.0 + 0.25 * 8.0));
  CHECK(agent.replay().reward_at(2) == Approx(4.0 + 0.5 * 8.0));
  CHECK(agent.replay().reward_at(3) == Approx(8.0));
  agent.observe(obs, 0, 1.0, obs, false);
  agent.observe(obs, 0, 1.0, obs, false, true);  // truncated: the state three steps on never comes
  agent.observe(obs, 1, 1.0, obs, false);
  agent.observe(obs, 1, 1.0, obs, false);
  CHECK(agent.replay().size() == 4);
  agent.observe(obs, 1, 1.0, obs, false);
  CHECK(agent.replay().size() == 5);  // only transitions of the new episode
  CHECK(agent.replay().action_at(4) == 1);
}

TEST_CASE("dqn presets differ as documented and unknown presets are named", "[dqn][config]") {
  const DqnConfig seed = dqn_preset("seed002");
  CHECK(seed.hidden == std::vector<int>{24, 18, 14});
  CHECK(seed.exploration == "softmax");
  CHECK(seed.temperature == 700);
  CHECK(seed.huber_delta == 1.0);
  CHECK(seed.reward_window == 1000);
  const DqnConfig modern = dqn_preset("modern");
  CHECK(modern.exploration == "epsilon_greedy");
  CHECK(modern.epsilon_start == 1.0);
  CHECK(modern.epsilon_end == 0.05);
  CHECK(modern.buffer_size == 100000);
  CHECK(modern.target_update_every == 500);
  const DqnConfig pushes = dqn_preset("pushes");
  CHECK(pushes.n_step == 5);
  CHECK(pushes.epsilon_repeat_max == 10);
  CHECK(pushes.tau == 0.01);
  CHECK(seed.n_step == 1);
  CHECK(seed.epsilon_repeat_max == 1);
  CHECK_THROWS_WITH(dqn_preset("rainbow"),
                    Catch::Contains("rainbow") && Catch::Contains("seed002") && Catch::Contains("modern"));
}

TEST_CASE("dqn config errors name the key and the value", "[dqn][config]") {
  const DqnConfig base = dqn_preset("seed002");
  CHECK_THROWS_WITH(dqn_config_from_json({{"temperature", -3}}, base), "dqn.temperature: -3 is not > 0");
  CHECK_THROWS_WITH(dqn_config_from_json({{"temprature", 700}}, base),
                    Catch::StartsWith("dqn.temprature: unknown key (value 700)") && Catch::Contains("temperature"));
  CHECK_THROWS_WITH(dqn_config_from_json({{"batch_size", "big"}}, base), "dqn.batch_size: \"big\" is not an integer");
  CHECK_THROWS_WITH(dqn_config_from_json({{"batch_size", 6.5}}, base), "dqn.batch_size: 6.5 is not an integer");
  CHECK_THROWS_WITH(dqn_config_from_json({{"gamma", 1.5}}, base), "dqn.gamma: 1.5 is not in [0, 1]");
  CHECK_THROWS_WITH(dqn_config_from_json({{"exploration", "greedy"}}, base), Catch::Contains("dqn.exploration: \"greedy\""));
  CHECK_THROWS_WITH(dqn_config_from_json({{"hidden", {24, 0}}}, base), Catch::Contains("dqn.hidden: [24,0]"));
  CHECK_THROWS_AS(dqn_config_from_json(nlohmann::json::array(), base), ConfigError);
}

TEST_CASE("dqn config overrides only the given keys and round-trips through json", "[dqn][config]") {
  const DqnConfig base = dqn_preset("modern");
  const DqnConfig c = dqn_config_from_json({{"temperature", 7000}, {"hidden", {8, 8}}, {"buffer_size", 1e4}}, base);
  CHECK(c.temperature == 7000);
  CHECK(c.hidden == std::vector<int>{8, 8});
  CHECK(c.buffer_size == 10000);
  CHECK(c.gamma == base.gamma);
  const DqnConfig back = dqn_config_from_json(to_json(c), DqnConfig{});
  CHECK(to_json(back) == to_json(c));
}

TEST_CASE("checkpoint from a different network shape is refused", "[dqn]") {
  Dqn agent(small_config(), 2, 2, 1);
  Dqn wider(small_config(), 2, 3, 1);
  CHECK_THROWS_WITH(wider.restore(agent.checkpoint()), Catch::Contains("actions"));
}

TEST_CASE("dqn update benchmark reports its setup and a positive rate", "[dqn][bench]") {
  const nlohmann::json r = bench_dqn_update(0.05);
  CHECK(r.at("bench") == "dqn-update");
  CHECK(r.at("batch") == 64);
  CHECK(r.at("buffer") == 100000);
  CHECK(r.at("network") == "6-24-18-14-12");
  CHECK(r.at("updates").get<int64_t>() > 0);
  CHECK(r.at("updates_per_s").get<double>() > 0.0);
}
