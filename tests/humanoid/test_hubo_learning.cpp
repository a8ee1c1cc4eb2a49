// Seed 000's learning on HUBO (host/app/hubo_learning): what each plane's agent is told about a
// step, and that a run is a pure function of its seed that a checkpoint resumes exactly.
#include <catch2/catch.hpp>

#include "host/app/hubo_learning.hpp"
#include "host/config/config_error.hpp"

using gaitlab::host::CmacQConfig;
using gaitlab::host::HuboFailure;
using gaitlab::host::HuboLearner;
using gaitlab::host::HuboTaskConfig;
using gaitlab::host::HuboWalk;

namespace {

HuboTaskConfig short_trials(double step_length) {
  HuboTaskConfig c;
  c.step_length_m = step_length;
  c.steps_per_trial = 3;
  c.settle_s = 0.5;
  return c;
}

}  // namespace

TEST_CASE("hubo-forward: a working final velocity walks with a pitch reward, none falls with the sagittal punishment",
          "[hubo]") {
  HuboWalk walk(short_trials(0.15));
  {
    const auto s = walk.reset();
    REQUIRE(s.sagittal.size() == 3);
    REQUIRE(s.coronal.size() == 2);
    // Standing, the centre of mass is about over the feet, at rest.
    CHECK(std::abs(s.sagittal[0]) < 0.05);
    CHECK(std::abs(s.sagittal[1]) < 0.05);
  }
  for (int k = 0; k < 3; ++k) {
    const auto r = walk.step(0.20, 0.05);
    CHECK(r.failure == HuboFailure::kNone);
    CHECK(r.coronal_reward == 0.0);
    // Positive, larger the more upright: 1 - max |pitch| / 2 deg.
    CHECK(r.sagittal_reward == Approx(1.0 - r.max_pitch_deg / 2.0));
    CHECK(r.sagittal_reward > 0.0);
    CHECK(r.placement_error_m < 0.03);
    // The torso moved ahead of the foot it is about to stand on.
    CHECK(r.trial_over == (k == 2));
  }
  CHECK(walk.steps() == 3);
  REQUIRE_THROWS_WITH(walk.step(0.2, 0.05), Catch::Contains("after the trial ended"));
  walk.reset();
  gaitlab::host::HuboStepReport r;
  for (int k = 0; k < 3 && !r.trial_over; ++k) r = walk.step(0.0, 0.05);  // stops dead at each step
  CHECK(r.failure == HuboFailure::kFall);
  CHECK(r.sagittal_reward == -10.0);
  CHECK_FALSE(r.success);
}

TEST_CASE("a HUBO learner is a pure function of its seed, and a checkpoint resumes it exactly", "[hubo]") {
  const CmacQConfig preset = gaitlab::host::cmac_q_preset("seed000", "hubo-step", 0.0);
  auto run = [&](int trials) {
    HuboLearner learner("hubo-step", short_trials(0.0), preset, 7);
    for (int k = 0; k < trials; ++k) learner.train_trial();
    return learner.checkpoint();
  };
  const nlohmann::json four = run(4);
  CHECK(four == run(4));
  CHECK(four["loop"]["episodes"] == 4);
  // Two trials, a checkpoint, a fresh learner restored from it, two more: the same four trials.
  HuboLearner resumed("hubo-step", short_trials(0.0), preset, 99);  // the seed is the checkpoint's now
  resumed.restore(run(2));
  resumed.train_trial();
  resumed.train_trial();
  CHECK(resumed.checkpoint() == four);
  // Another seed explores otherwise.
  HuboLearner other("hubo-step", short_trials(0.0), preset, 8);
  for (int k = 0; k < 4; ++k) other.train_trial();
  CHECK(other.checkpoint()["rng"] != four["rng"]);
}

TEST_CASE("hubo-forward adds the sagittal agent on top of a trained coronal one", "[hubo]") {
  const CmacQConfig step = gaitlab::host::cmac_q_preset("seed000", "hubo-step", 0.0);
  HuboLearner in_place("hubo-step", short_trials(0.0), step, 3);
  for (int k = 0; k < 12; ++k) in_place.train_trial();
  const nlohmann::json coronal = in_place.checkpoint().at("coronal");
  const CmacQConfig forward_config = gaitlab::host::cmac_q_preset("seed000", "hubo-forward", 0.15);
  CHECK(forward_config.gamma == 0.7);  // Table 6
  CHECK(forward_config.epsilon == 0.1);
  CHECK(gaitlab::host::cmac_q_preset("seed000", "hubo-forward", 0.20).gamma == 0.8);  // Table 7
  HuboLearner forward("hubo-forward", short_trials(0.15), forward_config, 3);
  forward.adopt_coronal(coronal, step);
  CHECK(forward.checkpoint().at("coronal").at("weights") == coronal.at("weights"));
  CHECK(forward.coronal_epsilon() == in_place.coronal_epsilon());
  const auto r = forward.train_trial();
  CHECK(r.steps >= 1);
  CHECK(forward.checkpoint().contains("sagittal"));
  // The coronal agent's grid is the task's; one from another grid is refused by name.
  HuboTaskConfig coarse = short_trials(0.15);
  coarse.sway_grid = {0.0, 0.05, 0.1};
  HuboLearner other("hubo-forward", coarse, forward_config, 3);
  REQUIRE_THROWS_WITH(other.adopt_coronal(coronal, step), Catch::Contains("coronal agent does not fit"));
  REQUIRE_THROWS_AS(HuboLearner("hubo-step", short_trials(0.15), step, 1), gaitlab::host::ConfigError);
  REQUIRE_THROWS_WITH(gaitlab::host::cmac_q_preset("fast", "hubo-step", 0.0),
                      Catch::Contains("\"fast\" is not a known preset"));
}
