// host/learn/cmac_q: the tile coder, a CMAC learning a known function, the seed's running-maximum
// scaling, and Q-learning finding a parameter the way seed 000's agents do.
#include <catch2/catch.hpp>

#include <cmath>

#include "host/learn/cmac_q.hpp"

using gaitlab::host::Cmac;
using gaitlab::host::CmacQ;
using gaitlab::host::CmacQConfig;
using gaitlab::host::make_rng;
using gaitlab::host::RunningMaxScaler;
using gaitlab::host::TileCoder;
using gaitlab::host::uniform_symmetric;

TEST_CASE("the tile coder gives one tile per tiling, shared by near states and not by far ones", "[cmac]") {
  const TileCoder coder(2, 8, 8);
  CHECK(coder.size() == 8 * 9 * 9);
  std::vector<int> a, b, c;
  coder.active({0.1, -0.3}, a);
  REQUIRE(a.size() == 8);
  for (size_t t = 0; t < a.size(); ++t) {
    CHECK(a[t] >= static_cast<int>(t) * 81);
    CHECK(a[t] < static_cast<int>(t + 1) * 81);
  }
  coder.active({0.12, -0.3}, b);  // a tenth of a tile away
  coder.active({0.9, 0.8}, c);
  int shared_near = 0, shared_far = 0;
  for (size_t t = 0; t < a.size(); ++t) {
    shared_near += a[t] == b[t];
    shared_far += a[t] == c[t];
  }
  CHECK(shared_near >= 6);
  CHECK(shared_far == 0);
  coder.active({5.0, -7.0}, b);  // clamped into [-1, 1]
  coder.active({1.0, -1.0}, c);
  CHECK(b == c);
  REQUIRE_THROWS_WITH(coder.active({0.1}, a), Catch::Contains("state has 1 components, not 2"));
  REQUIRE_THROWS_WITH(TileCoder(3, 8, 400), Catch::Contains("passes 2^24 tiles"));
}

TEST_CASE("a CMAC learns sin(pi x) cos(pi y) over [-1, 1]^2 to an RMS error under 0.05", "[cmac]") {
  const TileCoder coder(2, 16, 12);
  Cmac f(coder);
  auto truth = [](double x, double y) { return std::sin(M_PI * x) * std::cos(M_PI * y); };
  auto rng = make_rng(3);
  for (int i = 0; i < 40000; ++i) {
    const double x = uniform_symmetric(rng), y = uniform_symmetric(rng);
    f.train({x, y}, truth(x, y), 0.1);
  }
  double sq = 0.0;
  int n = 0;
  for (int i = 0; i <= 40; ++i) {
    for (int j = 0; j <= 40; ++j) {
      const double x = -1.0 + i / 20.0, y = -1.0 + j / 20.0;
      const double e = f.value({x, y}) - truth(x, y);
      sq += e * e;
      ++n;
    }
  }
  const double rms = std::sqrt(sq / n);
  INFO("RMS error " << rms);  // measured 0.021
  CHECK(rms < 0.05);
}

TEST_CASE("the running-maximum scaler starts at its initial maximum and grows with what it sees", "[cmac]") {
  RunningMaxScaler s(2, 0.1);
  const std::vector<double> first = s.scale({0.05, -0.02});
  CHECK(first[0] == Approx(0.5));
  CHECK(first[1] == Approx(-0.2));
  CHECK(s.scale({0.3, 0.0}) == std::vector<double>{1.0, 0.0});
  CHECK(s.maxima() == std::vector<double>{0.3, 0.1});
  CHECK(s.scale({-0.15, 0.0})[0] == Approx(-0.5));
  REQUIRE_THROWS_WITH(RunningMaxScaler(1, 0.0), Catch::Contains("initial state maximum 0.000000 must be > 0"));
}

namespace {

// Seed 000's coronal task reduced to its bones (the real one runs HUBO): one decision, a sway
// amount, per trial, which fails unless the sway lies in [0.050, 0.060] m.
struct SwayTrials {
  int trials_to_success = 0;   // the first successful trial, from 1
  int trials_to_converge = 0;  // the trial after which epsilon is 0
  double converged = 0.0;      // the greedy sway then
};

SwayTrials find_sway(uint64_t seed) {
  CmacQConfig config;
  for (int k = 0; k <= 20; ++k) config.actions.push_back(0.005 * k);
  CmacQ agent(config, 1);
  auto rng = make_rng(seed);
  SwayTrials r;
  for (int trial = 1; trial <= 200 && agent.epsilon() > 0.0; ++trial) {
    const std::vector<double> s{0.0};
    const int a = agent.act(s, rng);
    const double sway = agent.action_value(a);
    const bool ok = sway >= 0.050 - 1e-12 && sway <= 0.060 + 1e-12;
    agent.update(s, a, ok ? 0.0 : -1.0, s, true);
    agent.end_trial(ok);
    if (ok && r.trials_to_success == 0) r.trials_to_success = trial;
    if (agent.epsilon() == 0.0) r.trials_to_converge = trial;
  }
  r.converged = agent.action_value(agent.greedy({0.0}));
  return r;
}

}  // namespace

TEST_CASE("cmac-q finds a working sway amount and its epsilon reaches 0", "[cmac]") {
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const SwayTrials r = find_sway(seed);
    INFO("seed " << seed << ": first success at trial " << r.trials_to_success << ", epsilon 0 after " << r.trials_to_converge);
    CHECK(r.trials_to_success > 0);
    CHECK(r.trials_to_converge > 0);
    CHECK(r.trials_to_converge <= 40);
    CHECK(r.converged >= 0.050 - 1e-12);
    CHECK(r.converged <= 0.060 + 1e-12);
  }
  CHECK(find_sway(4).trials_to_converge == find_sway(4).trials_to_converge);  // a seed replays
}

TEST_CASE("cmac-q backs up the next state's best value and its checkpoint restores it exactly", "[cmac]") {
  CmacQConfig config;
  config.actions = {-1.0, 1.0};
  config.gamma = 0.5;
  config.alpha = 1.0;
  CmacQ agent(config, 1);
  // From s = -0.5, action 1 reaches s = 0.5, where action 0 is worth 2: Q(-0.5, 1) -> 0 + 0.5 * 2.
  for (int i = 0; i < 50; ++i) agent.update({0.5}, 0, 2.0, {0.5}, true);
  CHECK(agent.q({0.5}, 0) == Approx(2.0));
  for (int i = 0; i < 50; ++i) agent.update({-0.5}, 1, 0.0, {0.5}, false);
  CHECK(agent.q({-0.5}, 1) == Approx(1.0));
  agent.end_trial(true);
  CmacQ copy(config, 1);
  copy.restore(agent.checkpoint());
  CHECK(copy.q({-0.5}, 1) == agent.q({-0.5}, 1));
  CHECK(copy.epsilon() == agent.epsilon());
  CmacQConfig other = config;
  other.actions = {0.0};
  CmacQ wrong(other, 1);
  REQUIRE_THROWS_WITH(wrong.restore(agent.checkpoint()), Catch::Contains("action grid differ"));
}

TEST_CASE("cmac-q config errors name the field and the value", "[cmac]") {
  CmacQConfig c;
  REQUIRE_THROWS_WITH(CmacQ(c, 1), Catch::Contains("actions is empty"));
  c.actions = {0.0};
  c.alpha = 0.0;
  REQUIRE_THROWS_WITH(CmacQ(c, 1), Catch::Contains("alpha 0.000000 must be in (0, 1]"));
  c.alpha = 0.2;
  c.gamma = 1.5;
  REQUIRE_THROWS_WITH(CmacQ(c, 1), Catch::Contains("gamma 1.500000 must be in [0, 1]"));
  c.gamma = 0.8;
  c.tilings = 0;
  REQUIRE_THROWS_WITH(CmacQ(c, 1), Catch::Contains("tilings 0.000000 must be >= 1"));
  // The config file's cmac-q section: the key and the value, in the words of every section.
  const CmacQConfig base = gaitlab::host::cmac_q_preset("seed000", "hubo-forward", 0.2);
  CHECK(gaitlab::host::cmac_q_config_from_json({{"alpha", 0.5}}, base).alpha == 0.5);
  CHECK(gaitlab::host::to_json(base)["gamma"] == 0.8);
  REQUIRE_THROWS_WITH(gaitlab::host::cmac_q_config_from_json({{"alpha", 1.5}}, base),
                      Catch::Contains("cmac-q.alpha: 1.5 is not in (0, 1]"));
  REQUIRE_THROWS_WITH(gaitlab::host::cmac_q_config_from_json({{"tiles", 8}}, base),
                      Catch::Contains("cmac-q.tiles") && Catch::Contains("unknown key"));
  REQUIRE_THROWS_WITH(gaitlab::host::cmac_q_config_from_json({{"explore_per_trial", 1}}, base),
                      Catch::Contains("cmac-q.explore_per_trial: 1 is not true or false"));
}

namespace {

// A discrete task with the shape of seed 000's: each step the agent picks a parameter; the
// trial fails on a step whose parameter is outside the working band, and succeeds after
// `length` steps.
class BandTask : public gaitlab::host::Env {
 public:
  BandTask(int actions, int lo, int hi, int length) : lo_(lo), hi_(hi), length_(length) {
    spec_ = {"band", 1, actions, 0, 0.0};
  }
  const gaitlab::host::EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    t_ = 0;
    return {0.0f};
  }
  using Env::step;
  gaitlab::host::StepResult step(int action) override {
    gaitlab::host::StepResult r;
    ++t_;
    r.obs = {static_cast<float>(t_ % 2 == 0 ? 0.05 : -0.05)};
    r.terminated = action < lo_ || action > hi_;
    r.reward = r.terminated ? -1.0 : 0.0;
    r.truncated = !r.terminated && t_ >= length_;
    return r;
  }

 private:
  gaitlab::host::EnvSpec spec_;
  int lo_, hi_, length_, t_ = 0;
};

}  // namespace

TEST_CASE("train_cmac_trials converges when epsilon is 0 and the confirming trials succeed", "[cmac]") {
  BandTask task(11, 6, 7, 5);
  CmacQConfig config;
  for (int k = 0; k <= 10; ++k) config.actions.push_back(0.01 * k);
  const gaitlab::host::CmacTrials r = gaitlab::host::train_cmac_trials(task, config, 1, 200, 3);
  INFO("converged at trial " << r.converged_at << " of " << r.trials);
  REQUIRE(r.converged);
  CHECK(r.trials == r.converged_at + 3);
  for (int k = r.converged_at; k < r.trials; ++k) CHECK(r.success[static_cast<size_t>(k)] == 1);
  CHECK(r.greedy_action >= 0.06 - 1e-12);
  CHECK(r.greedy_action <= 0.07 + 1e-12);
  // Nothing works: it never converges and says so.
  BandTask impossible(11, 20, 20, 5);
  const gaitlab::host::CmacTrials none = gaitlab::host::train_cmac_trials(impossible, config, 1, 30, 3);
  CHECK_FALSE(none.converged);
  CHECK(none.trials == 30);
  BandTask wrong(5, 0, 4, 5);
  REQUIRE_THROWS_WITH(gaitlab::host::train_cmac_trials(wrong, config, 1, 5, 3), Catch::Contains("band has 5 actions, the grid 11"));
}

TEST_CASE("exploring a trial at a time converges where exploring every step of a long trial stalls", "[cmac]") {
  // 20-step trials, 3 working actions of 21: per-step exploration almost always throws a trial
  // away, so epsilon seldom decays; per-trial exploration tries one value per trial.
  CmacQConfig config;
  for (int k = 0; k <= 20; ++k) config.actions.push_back(0.005 * k);
  config.resolution = 2;  // coarse: the working value hardly depends on the state
  CmacQConfig per_trial = config;
  per_trial.explore_per_trial = true;
  int slow_total = 0, fast_total = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    BandTask a(21, 13, 15, 20), b(21, 13, 15, 20);
    const gaitlab::host::CmacTrials slow = gaitlab::host::train_cmac_trials(a, config, seed, 400, 3);
    const gaitlab::host::CmacTrials fast = gaitlab::host::train_cmac_trials(b, per_trial, seed, 400, 3);
    INFO("seed " << seed << ": per step " << slow.converged_at << ", per trial " << fast.converged_at);
    REQUIRE(fast.converged);
    CHECK(fast.converged_at <= 30);  // measured 19-24
    CHECK(fast.greedy_action >= 0.065 - 1e-12);
    CHECK(fast.greedy_action <= 0.075 + 1e-12);
    slow_total += slow.converged ? slow.converged_at : 400;
    fast_total += fast.converged_at;
  }
  CHECK(fast_total < slow_total);
}
