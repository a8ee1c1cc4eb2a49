// The replay buffer's binary sidecar beside checkpoints/latest.json: round trips, the checkpoints
// written before it, every way the sidecar can be wrong, and a save interrupted at each of its steps.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>

#include "host/config/config_error.hpp"
#include "host/learn/blob.hpp"
#include "host/learn/ddpg.hpp"
#include "host/learn/dqn.hpp"
#include "host/learn/rng.hpp"
#include "host/run/run_dir.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::host;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) { return gaitlab::test::fresh_dir("gaitlab-test-sidecar", name); }

nlohmann::json read_text(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

DqnConfig small_dqn() {
  DqnConfig c;
  c.hidden = {8};
  c.buffer_size = 64;
  c.batch_size = 4;
  return c;
}

// A DQN whose replay holds `n` transitions drawn from `seed`, and whose weights and moments have
// moved from their initial values.
Dqn& filled(Dqn& agent, int n, uint64_t seed) {
  Rng rng = make_rng(seed);
  for (int i = 0; i < n; ++i) {
    const std::vector<float> obs{static_cast<float>(uniform_symmetric(rng)), static_cast<float>(i)};
    const std::vector<float> next{static_cast<float>(uniform_symmetric(rng)), static_cast<float>(i + 1)};
    agent.replay().add(obs, i % 3, static_cast<float>(uniform_symmetric(rng)), next, i % 7 == 0);
  }
  for (int i = 0; i < 3; ++i) agent.update_once();
  return agent;
}

nlohmann::json state_of(const Dqn& agent) { return {{"learner", "dqn"}, {"agent", agent.checkpoint()}}; }

// A run holding one checkpoint of a DQN with `n` transitions.
RunDir run_with_checkpoint(const fs::path& root, const nlohmann::json& state) {
  RunDir run = RunDir::create(root, "r");
  run.write_config({{"seed", 1}});
  run.write_checkpoint_and_policy(state, {{"learner", "dqn"}});
  return run;
}

// The checkpoint of a DQN of another seed restored from the run's checkpoint: everything it holds
// must have come from the files.
nlohmann::json resumed_dqn(const RunDir& run) {
  Dqn resumed(small_dqn(), 2, 3, 999);
  resumed.restore(run.read_checkpoint().value().at("agent"));
  return resumed.checkpoint();
}

void overwrite(const fs::path& p, const nlohmann::json& j) { std::ofstream(p, std::ios::trunc) << j.dump(); }

}  // namespace

TEST_CASE("a dqn checkpoint round trips through latest.json and a binary sidecar holding its replay", "[sidecar]") {
  const fs::path root = fresh_dir("dqn");
  Dqn original(small_dqn(), 2, 3, 1);
  filled(original, 40, 7);
  RunDir run = run_with_checkpoint(root, state_of(original));
  const fs::path dir = run.checkpoint_path().parent_path();
  CHECK(names_in(dir) == std::set<std::string>{"latest.json", "blobs-000001.bin"});

  // latest.json names the sidecar with its length and checksum; the records are a reference into it.
  const nlohmann::json text = read_text(run.checkpoint_path());
  CHECK(text["blobs"]["file"] == "blobs-000001.bin");
  CHECK(text["blobs"]["bytes"] == fs::file_size(dir / "blobs-000001.bin"));
  CHECK(text["blobs"]["fnv1a64"].get<std::string>().size() == 16);
  const nlohmann::json& records = text["agent"]["replay"]["records"];
  CHECK(records["blob"]["offset"] == 8);
  CHECK(records["blob"]["bytes"] == 40 * (2 + 2 + 1 + 2) * 4);  // obs, next_obs, action, reward, done

  CHECK_FALSE(run.read_checkpoint()->contains("blobs"));
  CHECK(resumed_dqn(run) == original.checkpoint());

  // The next save goes to a new sidecar and removes the old one once latest.json names the new one.
  filled(original, 10, 8);
  run.write_checkpoint(state_of(original));
  CHECK(names_in(dir) == std::set<std::string>{"latest.json", "blobs-000002.bin"});
  CHECK(resumed_dqn(run) == original.checkpoint());

  // A checkpoint without binary values (neat, ars) needs no sidecar, and leaves none behind.
  run.write_checkpoint({{"learner", "neat"}, {"neat", {{"generation", 3}}}});
  CHECK(names_in(dir) == std::set<std::string>{"latest.json"});
  CHECK(*run.read_checkpoint() == nlohmann::json{{"learner", "neat"}, {"neat", {{"generation", 3}}}});
  fs::remove_all(root);
}

TEST_CASE("a ddpg checkpoint round trips through latest.json and its sidecar", "[sidecar]") {
  const fs::path root = fresh_dir("ddpg");
  DdpgConfig config;
  config.actor_hidden = {8};
  config.critic_hidden = {8};
  config.buffer_size = 50;
  config.batch_size = 4;
  config.learning_starts = 10;
  Ddpg original(config, 3, 2, 1);
  Rng rng = make_rng(3);
  for (int i = 0; i < 30; ++i) {
    const std::vector<float> obs{static_cast<float>(uniform_symmetric(rng)), 0.5f, static_cast<float>(i)};
    original.observe(obs, original.act(obs), uniform_symmetric(rng), obs, i % 9 == 0);
  }
  REQUIRE(original.updates() > 0);
  RunDir run = run_with_checkpoint(root, {{"learner", "ddpg"}, {"agent", original.checkpoint()}});
  CHECK(read_text(run.checkpoint_path())["agent"]["replay"]["records"].contains("blob"));

  Ddpg resumed(config, 3, 2, 999);
  resumed.restore(run.read_checkpoint()->at("agent"));
  CHECK(resumed.checkpoint() == original.checkpoint());
  fs::remove_all(root);
}

TEST_CASE("a checkpoint written before sidecars, its replay inline as base64, still resumes with its replay",
          "[sidecar]") {
  const fs::path root = fresh_dir("inline");
  Dqn original(small_dqn(), 2, 3, 1);
  filled(original, 25, 4);
  nlohmann::json old = state_of(original);
  nlohmann::json& records = old["agent"]["replay"]["records"];
  const std::vector<uint8_t> bytes = records.get_binary();
  records = bytes_to_base64(bytes.data(), bytes.size());
  {
    RunDir run = RunDir::create(root, "r");
    run.write_config({{"seed", 1}});
    atomic_write(run.checkpoint_path(), old.dump() + "\n");  // as hostd wrote checkpoints then
  }
  RunDir run = RunDir::open(root / "r");
  CHECK(resumed_dqn(run) == original.checkpoint());

  // Its next save is in the new format.
  run.write_checkpoint(state_of(original));
  CHECK(read_text(run.checkpoint_path())["blobs"]["file"] == "blobs-000001.bin");
  CHECK(run.read_checkpoint()->at("agent") == original.checkpoint());
  fs::remove_all(root);
}

TEST_CASE("a sidecar that is missing, truncated or corrupt is a configuration error naming the file", "[sidecar]") {
  const fs::path root = fresh_dir("bad");
  Dqn agent(small_dqn(), 2, 3, 1);
  filled(agent, 20, 2);
  RunDir run = run_with_checkpoint(root, state_of(agent));
  const fs::path sidecar = run.checkpoint_path().parent_path() / "blobs-000001.bin";
  const nlohmann::json text = read_text(run.checkpoint_path());

  SECTION("missing") {
    fs::remove(sidecar);
    CHECK_THROWS_AS(read_run_checkpoint(run.path()), ConfigError);
    CHECK_THROWS_WITH(read_run_checkpoint(run.path()), Catch::Contains("blobs-000001.bin") && Catch::Contains("missing"));
  }
  SECTION("truncated") {
    fs::resize_file(sidecar, fs::file_size(sidecar) - 1);
    CHECK_THROWS_AS(run.read_checkpoint(), ConfigError);
    CHECK_THROWS_WITH(run.read_checkpoint(), Catch::Contains(sidecar.string()) && Catch::Contains("truncated"));
  }
  SECTION("a flipped byte") {
    std::fstream f(sidecar, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
    f.close();
    CHECK_THROWS_AS(run.read_checkpoint(), ConfigError);
    CHECK_THROWS_WITH(run.read_checkpoint(), Catch::Contains(sidecar.string()) && Catch::Contains("checksum"));
  }
  SECTION("a record that names no sidecar file") {
    nlohmann::json bad = text;
    bad["blobs"]["file"] = "../config.json";
    overwrite(run.checkpoint_path(), bad);
    CHECK_THROWS_AS(run.read_checkpoint(), ConfigError);
    CHECK_THROWS_WITH(run.read_checkpoint(), Catch::Contains("latest.json") && Catch::Contains("../config.json"));
  }
  SECTION("a reference past the sidecar's end") {
    nlohmann::json bad = text;
    bad["agent"]["replay"]["records"]["blob"]["offset"] = text["blobs"]["bytes"].get<uint64_t>();
    overwrite(run.checkpoint_path(), bad);
    CHECK_THROWS_AS(run.read_checkpoint(), ConfigError);
    CHECK_THROWS_WITH(run.read_checkpoint(), Catch::Contains("blobs-000001.bin") && Catch::Contains("outside"));
  }
  fs::remove_all(root);
}

TEST_CASE("a save interrupted at any step leaves a checkpoint that loads with the replay it names", "[sidecar]") {
  // A save's steps: sidecar .tmp, sidecar renamed, latest.json.tmp, latest.json renamed, old sidecar
  // deleted. A kill between any two leaves the files of one of these states; opening the run must
  // load the old checkpoint before latest.json's rename and the new one after it, and tidy up.
  const fs::path root = fresh_dir("interrupted");
  Dqn old_agent(small_dqn(), 2, 3, 1);
  filled(old_agent, 20, 1);
  Dqn new_agent(small_dqn(), 2, 3, 2);
  filled(new_agent, 30, 2);
  {
    RunDir run = run_with_checkpoint(root, state_of(old_agent));
  }
  // The new save's files, made by a run whose second save is the new state (so: generation 2).
  const fs::path other = root / "other" / "checkpoints";
  {
    RunDir made = RunDir::create(root, "other");
    made.write_checkpoint(state_of(old_agent));
    made.write_checkpoint(state_of(new_agent));
  }
  const fs::path dir = root / "r" / "checkpoints";
  const fs::path new_sidecar = other / "blobs-000002.bin";
  const auto copy = [](const fs::path& from, const fs::path& to) {
    fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  };
  const Dqn* expected = &old_agent;
  SECTION("killed while writing the sidecar") { copy(new_sidecar, dir / "blobs-000002.bin.tmp"); }
  SECTION("killed after the sidecar's rename") { copy(new_sidecar, dir / "blobs-000002.bin"); }
  SECTION("killed while writing latest.json") {
    copy(new_sidecar, dir / "blobs-000002.bin");
    std::ofstream(dir / "latest.json.tmp") << "{\"learner\": \"dq";
  }
  SECTION("killed after latest.json's rename, before the old sidecar's deletion") {
    copy(new_sidecar, dir / "blobs-000002.bin");
    copy(other / "latest.json", dir / "latest.json");
    expected = &new_agent;
  }
  RunDir run = RunDir::open(root / "r");
  const std::string kept = expected == &old_agent ? "blobs-000001.bin" : "blobs-000002.bin";
  CHECK(names_in(dir) == std::set<std::string>{"latest.json", kept});
  CHECK(resumed_dqn(run) == expected->checkpoint());
  // And the run saves on: the next sidecar's name is one no checkpoint has used.
  run.write_checkpoint(state_of(new_agent));
  CHECK(names_in(dir).size() == 2);
  CHECK(resumed_dqn(run) == new_agent.checkpoint());
  fs::remove_all(root);
}

TEST_CASE("a save that fails after writing its sidecar keeps the previous pair and removes the new sidecar",
          "[sidecar]") {
  const fs::path root = fresh_dir("failed");
  Dqn agent(small_dqn(), 2, 3, 1);
  filled(agent, 20, 1);
  const nlohmann::json first = state_of(agent);
  RunDir run = run_with_checkpoint(root, first);
  const fs::path dir = run.checkpoint_path().parent_path();
  fs::create_directory(dir / "latest.json.tmp");  // latest.json's temporary cannot be written, as on a full disk
  filled(agent, 5, 2);
  CHECK_THROWS_WITH(run.write_checkpoint_and_policy(state_of(agent), {{"learner", "dqn"}}),
                    Catch::Contains("latest.json.tmp"));
  CHECK(names_in(dir) == std::set<std::string>{"latest.json", "latest.json.tmp", "blobs-000001.bin"});
  CHECK(*run.read_checkpoint() == first);
  fs::remove_all(root);
}
