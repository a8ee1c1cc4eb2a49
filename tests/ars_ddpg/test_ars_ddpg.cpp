#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "host/learn/ars.hpp"
#include "host/learn/ddpg.hpp"
#include "host/learn/mlp.hpp"
#include "host/learn/normalizer.hpp"
#include "host/learn/replay_buffer.hpp"
#include "tests/learn/through_storage.hpp"

using namespace gaitlab::host;

namespace {

// d independent integrators: x' = clamp(x + 0.2 a, -2, 2), reward -|x'|^2, 40 steps. The start
// state of episode k depends only on (seed, k), so a fresh env told to start at episode k continues
// the sequence of one that has run k episodes. The optimum drives every x to 0 in a few steps.
class Integrator : public Env {
 public:
  static constexpr int kSteps = 40;
  Integrator(int dim, uint64_t seed, int64_t first_episode = 0)
      : spec_{"integrator", dim, 0, dim, 0.0}, seed_(seed), episode_(first_episode), x_(static_cast<size_t>(dim)) {}
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    Rng rng = make_rng(seed_, static_cast<uint64_t>(episode_++));
    for (float& x : x_) x = static_cast<float>(2.0 * uniform01(rng) - 1.0);
    t_ = 0;
    return x_;
  }
  StepResult step(const std::vector<float>& action) override {
    REQUIRE(action.size() == x_.size());
    StepResult r;
    for (size_t i = 0; i < x_.size(); ++i) {
      REQUIRE(std::abs(action[i]) <= 1.0f);
      x_[i] = std::clamp(x_[i] + 0.2f * action[i], -2.0f, 2.0f);
      r.reward -= static_cast<double>(x_[i]) * x_[i];
    }
    r.obs = x_;
    r.truncated = ++t_ >= kSteps;
    return r;
  }

 private:
  EnvSpec spec_;
  uint64_t seed_;
  int64_t episode_;
  int t_ = 0;
  std::vector<float> x_;
};

EnvFactory integrator_factory(int dim) {
  return [dim](uint64_t seed) { return std::make_unique<Integrator>(dim, seed); };
}

template <typename Policy>
double mean_return(const Policy& act, int dim, int episodes) {
  Integrator env(dim, 999);
  double total = 0.0;
  for (int e = 0; e < episodes; ++e) {
    std::vector<float> obs = env.reset();
    while (true) {
      StepResult r = env.step(act(obs));
      total += r.reward;
      if (r.truncated || r.terminated) break;
      obs = r.obs;
    }
  }
  return total / episodes;
}

double zero_action_return(int dim) {
  return mean_return([dim](const std::vector<float>&) { return std::vector<float>(static_cast<size_t>(dim), 0.0f); },
                     dim, 20);
}

class FakeContext : public TrainContext {
 public:
  int64_t max_steps = INT64_MAX;
  int64_t max_episodes = INT64_MAX;
  int64_t max_iterations = INT64_MAX;
  std::vector<EpisodeStats> reports;
  nlohmann::json checkpoint;
  nlohmann::json policy;
  int checkpoints = 0;

  bool should_stop(int64_t total_steps, int64_t episodes) const override {
    return total_steps >= max_steps || episodes >= max_episodes;
  }
  bool should_stop(int64_t total_steps, int64_t episodes, int64_t iterations) const override {
    return should_stop(total_steps, episodes) || iterations >= max_iterations;
  }
  void on_episode(const EpisodeStats& stats) override { reports.push_back(stats); }
  // As the run directory stores it, so the round trip covers serialisation too.
  void save_checkpoint(const nlohmann::json& state) override {
    checkpoint = gaitlab::test::through_storage(state);
    ++checkpoints;
  }
  void save_policy(const nlohmann::json& p) override { policy = nlohmann::json::parse(p.dump()); }
};

ArsConfig small_ars(const std::string& version) {
  ArsConfig c;
  c.version = version;
  c.step_size = 0.1;
  c.noise = 0.1;
  c.directions = 8;
  c.top_directions = 4;
  return c;
}

DdpgConfig small_ddpg() {
  DdpgConfig c;
  c.actor_hidden = {32, 32};
  c.critic_hidden = {32, 32};
  c.actor_learning_rate = 1e-3;
  c.critic_learning_rate = 1e-3;
  c.batch_size = 64;
  c.buffer_size = 5000;
  c.learning_starts = 200;
  c.gamma = 0.95;
  c.tau = 0.01;
  c.policy_frequency = 2;
  return c;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Shared pieces
// ---------------------------------------------------------------------------------------------

TEST_CASE("running normaliser matches a two-pass mean and std, also when merged from parts") {
  Rng rng = make_rng(7);
  std::vector<std::vector<float>> xs;
  for (int i = 0; i < 500; ++i) {
    xs.push_back({static_cast<float>(3.0 + 2.0 * standard_normal(rng)), static_cast<float>(-1.0 + 0.1 * uniform01(rng)),
                  5.0f});
  }
  RunningNormalizer whole(3);
  RunningNormalizer part_a(3);
  RunningNormalizer part_b(3);
  for (size_t i = 0; i < xs.size(); ++i) {
    whole.update(xs[i]);
    (i < 123 ? part_a : part_b).update(xs[i]);
  }
  part_a.merge(part_b);
  for (int d = 0; d < 3; ++d) {
    double mean = 0.0;
    for (const auto& x : xs) mean += x[static_cast<size_t>(d)];
    mean /= static_cast<double>(xs.size());
    double var = 0.0;
    for (const auto& x : xs) var += (x[static_cast<size_t>(d)] - mean) * (x[static_cast<size_t>(d)] - mean);
    var /= static_cast<double>(xs.size());
    CHECK(whole.mean()[static_cast<size_t>(d)] == Approx(mean).epsilon(1e-12));
    CHECK(whole.variance(d) == Approx(var).epsilon(1e-9).margin(1e-12));
    CHECK(part_a.mean()[static_cast<size_t>(d)] == Approx(mean).epsilon(1e-12));
    CHECK(part_a.variance(d) == Approx(var).epsilon(1e-9).margin(1e-12));
  }
  CHECK(whole.std_dev(2) == 1.0);  // a constant component passes through unscaled
  CHECK(part_a.count() == 500);

  const RunningNormalizer back = RunningNormalizer::from_json(nlohmann::json::parse(whole.to_json().dump()), 3);
  CHECK(back.mean() == whole.mean());
  CHECK(back.variance(0) == whole.variance(0));
  CHECK_THROWS_AS(RunningNormalizer::from_json(whole.to_json(), 4), ConfigError);
}

TEST_CASE("mlp input gradient matches finite differences") {
  Rng rng = make_rng(3);
  const Mlp net({5, 7, 6, 2}, rng);
  Eigen::MatrixXf x(5, 3);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(standard_normal(rng));
  Eigen::MatrixXf w(2, 3);  // loss = sum(w .* output): dLoss/doutput = w
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<float>(standard_normal(rng));
  MlpWorkspace ws;
  net.forward(x, ws);
  Eigen::MatrixXf grad_in;
  net.backward_input(w, ws, grad_in);
  REQUIRE(grad_in.rows() == 5);
  REQUIRE(grad_in.cols() == 3);
  auto loss = [&](const Eigen::MatrixXf& input) {
    MlpWorkspace tmp;
    return static_cast<double>((net.forward(input, tmp).array() * w.array()).sum());
  };
  const float h = 1e-3f;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::MatrixXf xp = x;
    Eigen::MatrixXf xm = x;
    xp.data()[i] += h;
    xm.data()[i] -= h;
    const double numeric = (loss(xp) - loss(xm)) / (2.0 * h);
    CHECK(grad_in.data()[i] == Approx(numeric).margin(2e-3).epsilon(1e-2));
  }
}

TEST_CASE("vector replay buffer returns stored transitions and restores from its stored checkpoint") {
  VectorReplayBuffer buffer(4, 2, 3);
  for (int i = 0; i < 6; ++i) {
    const float f = static_cast<float>(i);
    buffer.add({f, -f}, {f, f + 0.5f, -0.25f}, 10.0f * f, {f + 1, f}, i % 2 == 1);
  }
  CHECK(buffer.size() == 4);
  CHECK(buffer.added() == 6);
  VectorReplayBuffer copy(4, 2, 3);
  copy.restore(gaitlab::test::through_storage(buffer.to_json()));
  Rng a = make_rng(1);
  Rng b = make_rng(1);
  VectorReplayBatch ba(2, 3, 16);
  VectorReplayBatch bb(2, 3, 16);
  buffer.sample(a, ba);
  copy.sample(b, bb);
  CHECK(ba.actions == bb.actions);
  for (int k = 0; k < 16; ++k) {
    const float f = ba.obs(0, k);
    CHECK(f >= 2.0f);  // the two oldest were overwritten
    CHECK(ba.actions(1, k) == f + 0.5f);
    CHECK(ba.rewards(k) == 10.0f * f);
    CHECK(ba.next_obs(0, k) == f + 1);
    CHECK(ba.dones(k) == (static_cast<int>(f) % 2 == 1 ? 1.0f : 0.0f));
  }
  CHECK_THROWS_AS(buffer.add({1.0f}, {0, 0, 0}, 0.0f, {1.0f, 2.0f}, false), ConfigError);
}

// ---------------------------------------------------------------------------------------------
// ARS
// ---------------------------------------------------------------------------------------------

TEST_CASE("ars improves the return of a linear system within a few iterations") {
  for (const std::string version : {"V1", "V2", "V1-t", "V2-t"}) {
    INFO(version);
    Ars ars(small_ars(version), 2, 2, 11);
    const double before = mean_return([&](const std::vector<float>& o) { return ars.act(o); }, 2, 20);
    WorkerPool serial(1);
    for (int i = 0; i < 25; ++i) ars.iterate(integrator_factory(2), serial);
    const double after = mean_return([&](const std::vector<float>& o) { return ars.act(o); }, 2, 20);
    CHECK(before == Approx(zero_action_return(2)));  // M starts at 0
    CHECK(after > 0.5 * before);                     // at least halves the cost of doing nothing
    // Only V2 learns state statistics: V1 acts on raw observations.
    CHECK((ars.normalizer().count() > 0) == (version[1] == '2'));
  }
}

TEST_CASE("ars with the same seed gives the same first iteration and another seed does not") {
  Ars a(small_ars("V2-t"), 2, 2, 5);
  Ars b(small_ars("V2-t"), 2, 2, 5);
  Ars c(small_ars("V2-t"), 2, 2, 6);
  WorkerPool serial(1);
  const ArsIterationStats sa = a.iterate(integrator_factory(2), serial);
  const ArsIterationStats sb = b.iterate(integrator_factory(2), serial);
  c.iterate(integrator_factory(2), serial);
  CHECK(sa.mean_return == sb.mean_return);
  CHECK(sa.sigma_r == sb.sigma_r);
  CHECK(sa.steps == sb.steps);
  CHECK(a.weights() == b.weights());
  CHECK(a.weights() != c.weights());
  CHECK(a.weights().norm() > 0.0);
}

TEST_CASE("ars parallel evaluation gives exactly the serial result") {
  Ars serial(small_ars("V2-t"), 2, 2, 21);
  Ars parallel(small_ars("V2-t"), 2, 2, 21);
  WorkerPool one(1);
  WorkerPool three(3);
  for (int i = 0; i < 4; ++i) {
    const ArsIterationStats s = serial.iterate(integrator_factory(2), one);
    const ArsIterationStats p = parallel.iterate(integrator_factory(2), three);
    CHECK(s.mean_return == p.mean_return);
    CHECK(s.eval_return == p.eval_return);
  }
  CHECK(serial.weights() == parallel.weights());
  CHECK(serial.normalizer().mean() == parallel.normalizer().mean());
  CHECK(serial.normalizer().variance(1) == parallel.normalizer().variance(1));
  CHECK(serial.normalizer().count() > 0);
}

TEST_CASE("ars training resumed from a checkpoint continues exactly like an uninterrupted run") {
  const ArsConfig config = small_ars("V2-t");
  FakeContext whole;
  whole.max_iterations = 6;
  train_ars(integrator_factory(2), config, 42, whole, 2);

  FakeContext first;
  first.max_iterations = 3;
  train_ars(integrator_factory(2), config, 42, first, 1);
  FakeContext second;
  second.max_iterations = 6;
  const nlohmann::json saved = first.checkpoint;
  train_ars(integrator_factory(2), config, 42, second, 2, &saved);

  REQUIRE(whole.reports.size() == 6);
  REQUIRE(second.reports.size() == 3);
  CHECK(second.reports.back().episode_return == whole.reports.back().episode_return);
  CHECK(second.reports.back().total_steps == whole.reports.back().total_steps);
  // The counts a budget and the progress bar follow, resume included.
  CHECK(second.reports.back().generations == 6);
  CHECK(second.reports.back().total_episodes == whole.reports.back().total_episodes);
  CHECK(whole.reports.back().total_episodes == whole.reports.back().extra.at("episodes"));
  CHECK(second.policy == whole.policy);
  CHECK(whole.reports[0].extra.contains("ars/sigma_r"));

  // The saved policy acts exactly like the agent.
  const ArsPolicy policy(whole.policy);
  Ars agent(config, 2, 2, 42);
  agent.restore(whole.checkpoint.at("agent"));
  CHECK(policy.act({0.3f, -0.7f}) == agent.act({0.3f, -0.7f}));
  CHECK(Ars::policy_act(whole.policy, {0.3f, -0.7f}) == agent.act({0.3f, -0.7f}));
  CHECK(agent.act({0.3f, -0.7f}) != std::vector<float>{0.0f, 0.0f});
  CHECK_THROWS_AS(ArsPolicy(nlohmann::json{{"learner", "ddpg"}}), ConfigError);
  CHECK(policy.obs_dim() == 2);
}

TEST_CASE("ars config errors name the key and the value") {
  const ArsConfig walker = ars_preset("walker");
  CHECK(walker.version == "V2-t");
  CHECK(ars_config_from_json(to_json(walker), ArsConfig{}).directions == walker.directions);
  CHECK(ars_config_from_json({{"directions", 32}, {"top_directions", 16}}, walker).top_directions == 16);
  CHECK_THROWS_WITH(ars_config_from_json({{"noise", -0.5}}, walker),
                    Catch::Contains("ars.noise") && Catch::Contains("-0.5"));
  CHECK_THROWS_WITH(ars_config_from_json({{"version", "V3"}}, walker),
                    Catch::Contains("ars.version") && Catch::Contains("V3"));
  CHECK_THROWS_WITH(ars_config_from_json({{"top_directions", 40}}, walker),
                    Catch::Contains("ars.top_directions") && Catch::Contains("40"));
  CHECK_THROWS_WITH(ars_config_from_json({{"alpha", 1}}, walker), Catch::Contains("ars.alpha"));
  CHECK_THROWS_WITH(ars_preset("hopper"), Catch::Contains("hopper"));
}

// ---------------------------------------------------------------------------------------------
// DDPG
// ---------------------------------------------------------------------------------------------

TEST_CASE("ddpg improves the return of the integrator within a tiny budget") {
  DdpgConfig config = small_ddpg();
  Integrator env(1, 17);
  FakeContext ctx;
  ctx.max_steps = 3000;
  train_ddpg(env, config, 3, ctx, nullptr);
  const DdpgPolicy trained(ctx.policy);
  Ddpg untrained(config, 1, 1, 3);
  const double before = mean_return([&](const std::vector<float>& o) { return untrained.act_greedy(o); }, 1, 20);
  const double after = mean_return([&](const std::vector<float>& o) { return trained.act(o); }, 1, 20);
  INFO("before " << before << " after " << after << " zero-action " << zero_action_return(1));
  CHECK(after > before);
  CHECK(after > 0.5 * zero_action_return(1));
  REQUIRE(!ctx.reports.empty());
  CHECK(ctx.reports.back().extra.contains("losses/qf_loss"));
  CHECK(ctx.reports.back().extra.contains("losses/actor_loss"));
  CHECK(ctx.reports.back().total_episodes == static_cast<int64_t>(ctx.reports.size()));
  CHECK(ctx.reports.back().generations == 0);
}

TEST_CASE("ddpg with the same seed gives the same first updates") {
  for (const std::string noise : {"gaussian", "ou"}) {
    INFO(noise);
    DdpgConfig config = small_ddpg();
    config.noise = noise;
    config.learning_starts = 50;
    Ddpg a(config, 1, 1, 9);
    Ddpg b(config, 1, 1, 9);
    Ddpg c(config, 1, 1, 10);
    Integrator env_a(1, 1);
    Integrator env_b(1, 1);
    std::vector<float> oa = env_a.reset();
    std::vector<float> ob = env_b.reset();
    std::vector<float> last_loss_a;
    std::vector<float> last_loss_b;
    for (int t = 0; t < 80; ++t) {
      const auto aa = a.act(oa);
      const auto ab = b.act(ob);
      REQUIRE(aa == ab);
      StepResult ra = env_a.step(aa);
      StepResult rb = env_b.step(ab);
      const auto la = a.observe(oa, aa, ra.reward, ra.obs, ra.terminated);
      const auto lb = b.observe(ob, ab, rb.reward, rb.obs, rb.terminated);
      REQUIRE(la.has_value() == lb.has_value());
      if (la) {
        last_loss_a.push_back(la->critic_loss);
        last_loss_b.push_back(lb->critic_loss);
      }
      oa = ra.truncated ? env_a.reset() : ra.obs;
      ob = rb.truncated ? env_b.reset() : rb.obs;
    }
    CHECK(last_loss_a.size() == 30);
    CHECK(last_loss_a == last_loss_b);
    CHECK(a.actor().params() == b.actor().params());
    CHECK(a.actor().params() != c.actor().params());
  }
}

TEST_CASE("ddpg with reward_clip trains on clipped rewards and without it on the raw ones") {
  // Two agents with the same seed see the same transitions except one reward, -1 against -100: with
  // reward_clip 1 the updates are identical, without it they are not.
  auto losses_with = [](double clip, double big_reward) {
    DdpgConfig config = small_ddpg();
    config.learning_starts = 4;
    config.batch_size = 4;
    config.reward_clip = clip;
    Ddpg agent(config, 1, 1, 5);
    std::vector<float> losses;
    for (int t = 0; t < 12; ++t) {
      const std::vector<float> obs{0.1f * static_cast<float>(t)};
      const double reward = t == 2 ? big_reward : 0.5;
      if (const auto l = agent.observe(obs, {0.2f}, reward, obs, t == 2)) losses.push_back(l->critic_loss);
    }
    return losses;
  };
  CHECK(losses_with(1.0, -100.0) == losses_with(1.0, -1.0));
  CHECK(losses_with(0.0, -100.0) != losses_with(0.0, -1.0));
  CHECK_THROWS_WITH(ddpg_config_from_json({{"reward_clip", -2}}, DdpgConfig{}),
                    Catch::Contains("ddpg.reward_clip") && Catch::Contains("-2"));
}

TEST_CASE("ddpg training resumed from a checkpoint continues exactly like an uninterrupted run") {
  DdpgConfig config = small_ddpg();
  config.learning_starts = 100;
  config.noise = "ou";
  Integrator env_whole(1, 4);
  FakeContext whole;
  whole.max_episodes = 8;
  train_ddpg(env_whole, config, 8, whole, nullptr);

  Integrator env_first(1, 4);
  FakeContext first;
  first.max_episodes = 4;
  train_ddpg(env_first, config, 8, first, nullptr);
  Integrator env_second(1, 4, 4);  // continues the episode sequence
  FakeContext second;
  second.max_episodes = 8;
  const nlohmann::json saved = first.checkpoint;
  train_ddpg(env_second, config, 8, second, &saved);

  REQUIRE(whole.reports.size() == 8);
  REQUIRE(second.reports.size() == 4);
  CHECK(second.reports.back().episode_return == whole.reports.back().episode_return);
  CHECK(second.reports.back().total_steps == whole.reports.back().total_steps);
  CHECK(second.policy == whole.policy);
  CHECK(whole.reports.back().extra.at("updates").get<int64_t>() > 0);

  const DdpgPolicy policy(whole.policy);
  Ddpg agent(config, 1, 1, 8);
  agent.restore(whole.checkpoint.at("agent"));
  CHECK(policy.act({0.4f}) == agent.act_greedy({0.4f}));
  CHECK(Ddpg::policy_act(whole.policy, {0.4f}) == agent.act_greedy({0.4f}));
  CHECK(std::isfinite(agent.q_value({0.4f}, {0.1f})));
  CHECK_THROWS_AS(agent.q_value({0.4f, 0.1f}, {0.1f}), ConfigError);
  CHECK_THROWS_AS(DdpgPolicy(nlohmann::json{{"learner", "ars"}}), ConfigError);
}

TEST_CASE("ddpg config errors name the key and the value") {
  const DdpgConfig walker = ddpg_preset("walker");
  CHECK(walker.actor_hidden == std::vector<int>{128, 128});
  CHECK(walker.reward_clip == 1.0);
  CHECK(ddpg_config_from_json(to_json(walker), DdpgConfig{}).critic_learning_rate == walker.critic_learning_rate);
  CHECK_THROWS_WITH(ddpg_config_from_json({{"noise", "pink"}}, walker),
                    Catch::Contains("ddpg.noise") && Catch::Contains("pink"));
  CHECK_THROWS_WITH(ddpg_config_from_json({{"tau", 1.5}}, walker), Catch::Contains("ddpg.tau") && Catch::Contains("1.5"));
  CHECK_THROWS_WITH(ddpg_config_from_json({{"actor_hidden", {64, 0}}}, walker),
                    Catch::Contains("ddpg.actor_hidden") && Catch::Contains("[64,0]"));
  CHECK_THROWS_WITH(ddpg_config_from_json({{"batch", 3}}, walker), Catch::Contains("ddpg.batch"));
  CHECK_THROWS_WITH(ddpg_preset("td3"), Catch::Contains("td3"));
  CHECK_THROWS_AS(Ddpg(walker, 3, 0, 1), ConfigError);  // a discrete task has no action vector
}
