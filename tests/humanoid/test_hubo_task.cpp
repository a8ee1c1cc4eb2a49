// HuboWalk (host/env/hubo_task) in place, as task hubo-step uses it: a good sway runs the trial to
// its end, none fails it with the coronal punishment, and bad use is refused by name.
#include <catch2/catch.hpp>

#include "host/env/hubo_task.hpp"

using gaitlab::host::HuboFailure;
using gaitlab::host::HuboTaskConfig;
using gaitlab::host::HuboWalk;

TEST_CASE("hubo-step: a working sway ends the trial as a success, no sway as a failure", "[humanoid][hubo_task]") {
  HuboTaskConfig config;
  config.steps_per_trial = 4;
  HuboWalk walk(config);
  CHECK(walk.sway_grid().size() == 21);
  CHECK(walk.velocity_grid().size() == 13);
  const auto s0 = walk.reset();
  REQUIRE(s0.coronal.size() == 2);
  // Before the first step the torso is on the centre line, a hip's width from the left foot.
  CHECK(s0.coronal[0] == Approx(-0.0885).margin(0.005));
  gaitlab::host::HuboStepReport r;
  for (int k = 0; k < 4; ++k) {
    r = walk.step(0.0, 0.06);
    CHECK(r.failure == HuboFailure::kNone);
    CHECK(r.coronal_reward == 0.0);
    CHECK(r.max_roll_deg < 5.0);
    CHECK(r.trial_over == (k == 3));
  }
  CHECK(r.success);
  REQUIRE_THROWS_WITH(walk.step(0.0, 0.06), Catch::Contains("after the trial ended"));
  walk.reset();
  r = {};
  for (int k = 0; k < 4 && !r.trial_over; ++k) r = walk.step(0.0, 0.0);  // no sway at all
  CHECK(r.failure == HuboFailure::kRoll);
  CHECK(r.coronal_reward == -1.0);
  CHECK_FALSE(r.success);
  config.steps_per_trial = 0;
  REQUIRE_THROWS_WITH(HuboWalk(config), Catch::Contains("steps_per_trial 0 must be >= 1"));
}
