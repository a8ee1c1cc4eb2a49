// The walker tasks (host/env/walker_task): `walker` (Box2D) and `walker-ode` behind the Env
// interface. What the Env promises is the same for both, so those tests run on both.
#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "host/env/walker_task.hpp"
#include "host/learn/bench.hpp"
#include "host/learn/hold_pose.hpp"

using gaitlab::host::EnvFactory;
using gaitlab::host::OdeWalkerTask;
using gaitlab::host::StepResult;
using gaitlab::host::WalkerTask;
using gaitlab::host::WalkerTaskConfig;
using gaitlab::host::hold_pose;

namespace {

template <class Task>
EnvFactory factory_of() {
  if constexpr (std::is_same_v<Task, WalkerTask>) {
    return gaitlab::host::walker_factory();
  } else {
    return gaitlab::host::ode_walker_factory();
  }
}

}  // namespace

TEST_CASE("walker is BipedalWalker-v3: 24 observations, 4 actions, solved at 300", "[walker_task]") {
  WalkerTask task(1);
  CHECK(task.spec().name == "walker");
  CHECK(task.spec().obs_dim == 24);
  CHECK(task.spec().action_dim == 4);
  CHECK(task.spec().action_count == 0);
  CHECK(task.spec().solved_return == 300.0);
  const auto s = task.reset();
  REQUIRE(s.size() == 24);
  CHECK(s[8] == 1.0f);  // both feet on the start pad, as in the reference's first observation
  CHECK(s[13] == 1.0f);
}

TEST_CASE("walker: limp motors fold the legs and the fall ends the episode with -100", "[walker_task]") {
  WalkerTask task(17);
  task.reset();
  StepResult r;
  int steps = 0;
  for (; steps < 500 && !r.terminated; ++steps) r = task.step({0, 0, 0, 0});
  REQUIRE(r.terminated);
  CHECK(r.fell);
  CHECK(r.reward == -100.0);
  CHECK_FALSE(r.truncated);
  CHECK(steps > 100);  // the reference takes 117-122 steps to fold
  CHECK_THROWS_AS(task.step({0, 0, 0, 0}), std::logic_error);
}

TEMPLATE_TEST_CASE("a walker task replays its episodes from its seed, each on new terrain", "[walker_task]", WalkerTask,
                   OdeWalkerTask) {
  TestType a(5), b(5), c(6);
  CHECK(a.reset() == b.reset());
  c.reset();
  CHECK(a.model().terrain_y() != c.model().terrain_y());
  const auto first_terrain = a.model().terrain_y();
  const StepResult ra = a.step({0.5f, 0.0f, -0.5f, 0.0f});
  const StepResult rb = b.step({0.5f, 0.0f, -0.5f, 0.0f});
  CHECK(ra.obs == rb.obs);
  CHECK(ra.reward == rb.reward);
  a.reset();
  CHECK(a.model().terrain_y() != first_terrain);
}

TEMPLATE_TEST_CASE("a walker episode is truncated at episode_steps without a fall", "[walker_task]", WalkerTask,
                   OdeWalkerTask) {
  WalkerTaskConfig config;
  config.episode_steps = 60;
  TestType task(21, config);
  auto s = task.reset();
  StepResult r;
  for (int i = 0; i < 60; ++i) {
    r = task.step(hold_pose(s));
    s = r.obs;
    if (i < 59) REQUIRE_FALSE(r.truncated);
  }
  CHECK(r.truncated);
  CHECK_FALSE(r.terminated);
  config.episode_steps = 0;
  CHECK_THROWS_WITH(TestType(1, config), Catch::Contains("episode_steps 0"));
}

TEMPLATE_TEST_CASE("a walker task refuses bad actions, naming the component", "[walker_task]", WalkerTask,
                   OdeWalkerTask) {
  TestType task(3);
  CHECK_THROWS_AS(task.step({0, 0, 0, 0}), std::logic_error);  // before reset
  task.reset();
  CHECK_THROWS_WITH(task.step({0, 0, 0}), Catch::Contains("3 components"));
  CHECK_THROWS_WITH(task.step({0, NAN, 0, 0}), Catch::Contains("component 1"));
  CHECK_THROWS_WITH(task.step({0, 0, INFINITY, 0}), Catch::Contains("component 2"));
  CHECK_THROWS_AS(task.step(1), std::logic_error);  // the discrete interface
}

TEMPLATE_TEST_CASE("a walker factory builds independent tasks", "[walker_task]", WalkerTask, OdeWalkerTask) {
  const EnvFactory factory = factory_of<TestType>();
  auto a = factory(5);
  auto b = factory(5);
  CHECK(a->spec().name == TestType(1).spec().name);
  CHECK(a->reset() == b->reset());
  // Stepping one twice first does not change what the other does.
  const auto a1 = a->step({0.5f, 0.0f, -0.5f, 0.0f});
  const auto a2 = a->step({0.0f, 0.3f, 0.0f, 0.3f});
  const auto b1 = b->step({0.5f, 0.0f, -0.5f, 0.0f});
  const auto b2 = b->step({0.0f, 0.3f, 0.0f, 0.3f});
  CHECK(a1.obs == b1.obs);
  CHECK(a2.obs == b2.obs);
}

// How fast it is belongs to `hostd bench walker-steps` (README); here only the report's shape.
TEST_CASE("bench walker-steps reports single and all-thread step rates", "[walker_task]") {
  const auto j = gaitlab::host::bench_env_steps("walker-steps", gaitlab::host::walker_factory(), 0.2);
  CHECK(j.at("bench") == "walker-steps");
  CHECK(j.at("steps_per_s_single").get<double>() > 0.0);
  CHECK(j.at("steps_per_s_all").get<double>() > 0.0);
  CHECK(j.at("threads").get<unsigned>() >= 1u);
}
