// The blind and scripted policies `hostd eval --baseline` runs against the Mega's task.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include "host/config/config_error.hpp"
#include "host/learn/baselines.hpp"

using namespace gaitlab::host;

namespace {

// Records the actions and answers with a scripted forward-axis reading (obs[2]).
class RecordingEnv : public Env {
 public:
  explicit RecordingEnv(std::vector<float> leans = {}) : leans_(std::move(leans)) {}
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override { return obs(0); }
  using Env::step;
  StepResult step(int action) override {
    actions.push_back(action);
    StepResult r;
    r.obs = obs(actions.size());
    return r;
  }
  std::vector<int> actions;

 private:
  std::vector<float> obs(size_t i) const {
    const float lean = i < leans_.size() ? leans_[i] : 0.0f;
    return {1.0f, 0.0f, lean, -1.0f, 0.0f, -lean};
  }
  EnvSpec spec_{"mega-balance", 6, 12};
  std::vector<float> leans_;
};

std::vector<int> run(const std::string& name, int steps, RecordingEnv env = RecordingEnv{}, uint64_t seed = 1) {
  Actor act = mega_baseline(name, env.spec(), seed)();
  std::vector<float> obs = env.reset();
  for (int i = 0; i < steps; ++i) obs = act(env, obs).obs;
  return env.actions;
}

}  // namespace

TEST_CASE("alternate-J turns joint J back and forth, and the gaits cycle a joint pair without undoing") {
  CHECK(run("alternate-4", 4) == std::vector<int>{4, 10, 4, 10});
  CHECK(run("gait-hips", 8) == std::vector<int>{0, 3, 6, 9, 0, 3, 6, 9});
  CHECK(run("gait-knees", 4) == std::vector<int>{1, 4, 7, 10});
  CHECK(run("gait-ankles", 4) == std::vector<int>{2, 5, 8, 11});
}

TEST_CASE("random draws every action, the same ones for the same seed, others for another") {
  const std::vector<int> a = run("random", 600);
  CHECK(a == run("random", 600));
  CHECK(a != run("random", 600, RecordingEnv{}, 2));
  for (int action = 0; action < 12; ++action) CHECK(std::count(a.begin(), a.end(), action) > 20);
}

TEST_CASE("lean turns the hips toward level, keeping the legs together, and walks the hip gait while level") {
  // Leaning back (forward axis > 0): positive hip steps pitch the body forward, one hip at a time.
  RecordingEnv back({0.2f, 0.2f, 0.2f, 0.2f});
  CHECK(run("lean", 4, back) == std::vector<int>{0, 3, 0, 3});
  RecordingEnv forward({-0.2f, -0.2f});
  CHECK(run("lean", 2, forward) == std::vector<int>{6, 9});
  // Level: the hips' gait.
  CHECK(run("lean", 4) == run("gait-hips", 4));
}

TEST_CASE("an unknown baseline or a task without the Mega's actions is refused by name") {
  const EnvSpec mega{"mega-balance", 6, 12};
  CHECK_THROWS_AS(mega_baseline("walk", mega, 1), ConfigError);
  CHECK_THROWS_WITH(mega_baseline("walk", mega, 1), Catch::Contains("walk") && Catch::Contains("gait-hips"));
  const EnvSpec walker{"walker", 24, 0, 4};
  CHECK_THROWS_WITH(mega_baseline("random", walker, 1), Catch::Contains("walker"));
  for (const std::string& name : mega_baseline_names()) CHECK_NOTHROW(mega_baseline(name, mega, 1));
}
