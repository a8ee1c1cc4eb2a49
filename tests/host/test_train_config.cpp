// hostd's configuration reader: inputs tests/fuzz's fuzz_config found to escape as JSON library
// errors (hostd's exit 1) instead of ConfigError (exit 2, naming the value).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "host/app/train_config.hpp"
#include "host/config/config_error.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::host;
namespace fs = std::filesystem;

TEST_CASE("a config number too large for a double is a ConfigError naming the file and the number") {
  const fs::path dir = gaitlab::test::fresh_dir("gaitlab-test", "huge-number");
  const fs::path file = dir / "huge.json";
  std::ofstream(file) << R"({"dqn": {"temperature": 1e400}})";
  try {
    (void)load_train_config(file, std::nullopt, "dqn", "mega-balance");
    FAIL("1e400 was accepted");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains(file.string()) && Catch::Contains("1e400"));
  }
  fs::remove_all(dir);
}

TEST_CASE("a run's config.json that is no object or names no learner or task by string is a ConfigError") {
  for (const char* text : {R"("dqn")", "[1, 2]", "null", R"({"learner": 5})", R"({"task_name": ["walker"]})",
                           R"({"learner": "ppo"})"}) {
    INFO(text);
    CHECK_THROWS_AS(train_config_from_json(nlohmann::json::parse(text)), ConfigError);
  }
  CHECK(train_config_from_json(nlohmann::json::parse(R"({"learner": "neat", "run": {}})")).learner == "neat");
}

TEST_CASE("a mega-balance run saved before action_ms and reward_undo existed resumes the task it ran") {
  const nlohmann::json saved = {{"learner", "dqn"},
                                {"task_name", "mega-balance"},
                                {"task", {{"reward_in_range", 0.2}, {"episode_steps", 100}}}};
  const TrainConfig old = train_config_from_json(saved);
  CHECK(old.mega_balance.action_ms == 0);
  CHECK(old.mega_balance.reward_undo == 0.2);  // undoing paid as any move in range
  CHECK(old.mega_balance.episode_steps == 100);
  // A run that saved them keeps its own values.
  nlohmann::json now = saved;
  now["task"]["action_ms"] = 90;
  now["task"]["reward_undo"] = -0.1;
  const TrainConfig current = train_config_from_json(now);
  CHECK(current.mega_balance.action_ms == 90);
  CHECK(current.mega_balance.reward_undo == -0.1);
}
