// The config tables that both read and write every learner's and task's section. config_golden.json
// holds each preset's section exactly as the hand-written to_json functions wrote it before the
// tables took over: the config.json and checkpoints of older runs, which must still load unchanged.
// Keys added since are in it too (mega-balance's action_ms, reward_undo); a run saved without them
// loads as it ran (train_config_from_json, tests/host/test_train_config.cpp).
#include <catch2/catch.hpp>

#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "host/config/config_fields.hpp"
#include "host/env/brat_walk.hpp"
#include "host/env/mega_balance.hpp"
#include "host/learn/ars.hpp"
#include "host/learn/ddpg.hpp"
#include "host/learn/dqn.hpp"
#include "host/learn/neat.hpp"

using namespace gaitlab::host;

namespace {

nlohmann::json golden() {
  std::ifstream in(std::string(GAITLAB_SOURCE_DIR) + "/tests/host/config_golden.json");
  REQUIRE(in);
  return nlohmann::json::parse(in);
}

// One section's writer and reader, for every preset the golden file names.
struct Section {
  std::string name;  // the golden file's key
  std::function<nlohmann::json(const std::string& preset)> write_preset;
  std::function<nlohmann::json(const nlohmann::json&)> read_then_write;  // from defaults, as a resume does
};

std::vector<Section> sections() {
  return {
      {"dqn", [](const std::string& p) { return to_json(dqn_preset(p)); },
       [](const nlohmann::json& j) { return to_json(dqn_config_from_json(j, DqnConfig{})); }},
      {"ddpg", [](const std::string& p) { return to_json(ddpg_preset(p)); },
       [](const nlohmann::json& j) { return to_json(ddpg_config_from_json(j, DdpgConfig{})); }},
      {"neat", [](const std::string& p) { return to_json(neat_preset(p)); },
       [](const nlohmann::json& j) { return to_json(neat_config_from_json(j, NeatConfig{})); }},
      {"ars", [](const std::string& p) { return to_json(p == "default" ? ArsConfig{} : ars_preset(p)); },
       [](const nlohmann::json& j) { return to_json(ars_config_from_json(j, ArsConfig{})); }},
      {"task",
       [](const std::string& p) {
         return p == "mega-balance" ? to_json(MegaBalanceConfig{}) : to_json(BratWalkConfig{});
       },
       [](const nlohmann::json& j) {
         // Both tasks share the section name "task"; the golden entry's keys say which it is.
         return j.contains("step_size") ? to_json(mega_balance_config_from_json(j, MegaBalanceConfig{}))
                                        : to_json(brat_walk_config_from_json(j, BratWalkConfig{}));
       }},
  };
}

}  // namespace

TEST_CASE("every learner's and task's config is written by its table exactly as older runs wrote it") {
  const nlohmann::json old = golden();
  int compared = 0;
  for (const Section& s : sections()) {
    for (const auto& [preset, written] : old.at(s.name).items()) {
      INFO(s.name << " " << preset);
      CHECK(s.write_preset(preset).dump() == written.dump());
      ++compared;
    }
  }
  CHECK(compared == 12);
}

TEST_CASE("an older run's config section reads back through the table to the same JSON") {
  const nlohmann::json old = golden();
  for (const Section& s : sections()) {
    for (const auto& [preset, written] : old.at(s.name).items()) {
      INFO(s.name << " " << preset);
      CHECK(s.read_then_write(written).dump() == written.dump());
    }
  }
}

TEST_CASE("a config read from values unlike every default writes those values back, field by field") {
  // A getter paired with the wrong member would write another field's value; only values that
  // differ from the defaults (and from each other) can show it.
  const nlohmann::json dqn = {{"adam_beta1", 0.5}, {"adam_beta2", 0.6}, {"epsilon_start", 0.7},
                              {"epsilon_end", 0.2}, {"batch_size", 7},   {"buffer_size", 9},
                              {"train_every", 3},   {"exploration", "epsilon_greedy"}, {"hidden", {5, 4}}};
  nlohmann::json expected = to_json(DqnConfig{});
  expected.update(dqn);
  CHECK(to_json(dqn_config_from_json(dqn, DqnConfig{})) == expected);

  const nlohmann::json ddpg = {{"actor_hidden", {3}}, {"critic_hidden", {4, 2}}, {"actor_learning_rate", 0.25},
                               {"critic_learning_rate", 0.125}, {"ou_theta", 0.5}, {"ou_dt", 0.75}};
  expected = to_json(DdpgConfig{});
  expected.update(ddpg);
  CHECK(to_json(ddpg_config_from_json(ddpg, DdpgConfig{})) == expected);

  const nlohmann::json neat = {{"c1_excess", 0.5}, {"c2_disjoint", 0.25}, {"c3_weight", 0.125},
                               {"bias_input", false}, {"recurrent", true}, {"threshold_step", 0.0625},
                               {"threshold_min", 0.03125}};
  expected = to_json(NeatConfig{});
  expected.update(neat);
  CHECK(to_json(neat_config_from_json(neat, NeatConfig{})) == expected);

  const nlohmann::json brat = {{"observe_joints", false}, {"observe_action", true}, {"observe_phase", false},
                               {"energy_cost", 0.5}, {"jerk_cost", 0.25}};
  expected = to_json(BratWalkConfig{});
  expected.update(brat);
  CHECK(to_json(brat_walk_config_from_json(brat, BratWalkConfig{})) == expected);
}

namespace {
struct Toy {
  double rate = 0.5;
  int count = 3;
  bool on = true;
  std::string mode = "a";
  std::vector<int> widths = {2};
};

ConfigFields<Toy> toy_fields() {
  return ConfigFields<Toy>("toy")
      .number("rate", &Toy::rate, config_range::positive, "is not > 0")
      .integer("count", &Toy::count, 1)
      .boolean("on", &Toy::on)
      .choice("mode", &Toy::mode, {"a", "b"})
      .layer_widths("widths", &Toy::widths);
}
}  // namespace

TEST_CASE("a config table's keys are exactly the keys it writes, and reading what it wrote changes nothing") {
  const ConfigFields<Toy> fields = toy_fields();
  const nlohmann::json j = fields.to_json(Toy{1.5, 4, false, "b", {3, 5}});
  CHECK(j == nlohmann::json{{"rate", 1.5}, {"count", 4}, {"on", false}, {"mode", "b"}, {"widths", {3, 5}}});
  std::vector<std::string> written;
  for (const auto& [key, value] : j.items()) written.push_back(key);
  CHECK(fields.keys() == written);
  CHECK(fields.to_json(fields.apply(j, Toy{})) == j);
}

TEST_CASE("a config table that names a key twice is refused when it is built") {
  CHECK_THROWS_WITH(toy_fields().integer("count", &Toy::count, 0),
                    Catch::Contains("toy.count") && Catch::Contains("twice"));
}

TEST_CASE("every learner's and task's table has exactly the keys older runs wrote") {
  const nlohmann::json old = golden();
  auto keys_of = [](const nlohmann::json& section) {
    std::vector<std::string> k;
    for (const auto& [key, value] : section.items()) k.push_back(key);
    return k;
  };
  // An unknown key is an error that lists the known ones: the table's own list.
  auto known = [](const std::function<void()>& read) {
    try {
      read();
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      return what.substr(what.find("known keys: ") + 12);
    }
    return std::string("(no error)");
  };
  auto joined = [](const std::vector<std::string>& k) {
    std::string s;
    for (const auto& x : k) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  const nlohmann::json bad = {{"no_such_key", 1}};
  CHECK(known([&] { (void)dqn_config_from_json(bad, {}); }) == joined(keys_of(old["dqn"]["seed002"])));
  CHECK(known([&] { (void)ddpg_config_from_json(bad, {}); }) == joined(keys_of(old["ddpg"]["cleanrl"])));
  CHECK(known([&] { (void)neat_config_from_json(bad, {}); }) == joined(keys_of(old["neat"]["xor"])));
  CHECK(known([&] { (void)ars_config_from_json(bad, {}); }) == joined(keys_of(old["ars"]["default"])));
  CHECK(known([&] { (void)mega_balance_config_from_json(bad, {}); }) ==
        joined(keys_of(old["task"]["mega-balance"])));
  CHECK(known([&] { (void)brat_walk_config_from_json(bad, {}); }) == joined(keys_of(old["task"]["brat-walk"])));
}
