// The blind and scripted walker policies `hostd eval --baseline` and `hostd compare` judge the
// walker learners against, on the walker task itself.
#include <catch2/catch.hpp>

#include "host/config/config_error.hpp"
#include "host/env/walker_task.hpp"
#include "host/learn/walker_baselines.hpp"

using namespace gaitlab::host;

TEST_CASE("the walker baselines fall where a blind policy must, and Gymnasium's heuristic walks some", "[walker_baselines]") {
  const EnvFactory walker = walker_factory();
  const EnvSpec spec = walker(1)->spec();
  WorkerPool pool(2);
  auto eval = [&](const std::string& name, uint64_t seed) {
    return evaluate_episodes(walker, walker_baseline(name, spec, seed), 6, seed, pool);
  };
  const EvalSummary zero = eval("zero", 3);
  CHECK(zero.falls == 6);
  CHECK(zero.max_return < -80.0);
  const EvalSummary hold = eval("hold-pose", 3);
  CHECK(hold.falls == 6);
  const EvalSummary random_a = eval("random", 3);
  CHECK(random_a.returns != eval("random", 4).returns);  // seeded: another seed, other torques
  // The same episodes whichever worker plays them: on one worker as on two.
  WorkerPool serial(1);
  CHECK(random_a.returns == evaluate_episodes(walker, walker_baseline("random", spec, 3), 6, 3, serial).returns);
  CHECK(random_a.max_return < 0.0);
  const EvalSummary heuristic = eval("heuristic", 3);
  CHECK(heuristic.max_return > 300.0);  // on some terrains it crosses to the end
  CHECK(heuristic.mean_return > zero.mean_return);
}

TEST_CASE("an unknown walker baseline, or a task that is not a walker, is refused by name", "[walker_baselines]") {
  const EnvSpec walker = walker_factory()(1)->spec();
  CHECK_THROWS_WITH(walker_baseline("lean", walker, 1), Catch::Contains("lean") && Catch::Contains("heuristic"));
  EnvSpec mega{"mega-balance", 6, 12, 0, 0.0};
  CHECK_THROWS_AS(walker_baseline("zero", mega, 1), ConfigError);
  CHECK_THROWS_WITH(walker_baseline("zero", mega, 1), Catch::Contains("mega-balance"));
}
