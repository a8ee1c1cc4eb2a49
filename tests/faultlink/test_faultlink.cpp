// gaitlab-faultlink between hostd and gaitlab-emu over real ptys: training survives a lossy, noisy,
// repeating or slow cable, and a relative move runs once however often the cable repeats it.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "tests/integration/child_process.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<json> read_jsonl(const fs::path& path) {
  std::vector<json> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
  return lines;
}

std::vector<json> events_of(const std::string& out, const std::string& name) {
  std::vector<json> found;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    const json e = json::parse(line, nullptr, false);
    if (!e.is_discarded() && e.value("event", "") == name) found.push_back(e);
  }
  return found;
}

// gaitlab-emu (the Mega) and gaitlab-faultlink in front of it, the relay's pty at dir/host.
struct Rig {
  Rig(const fs::path& dir, std::vector<std::string> faults)
      : dir(dir),
        emu({bin("gaitlab-emu"), "--robot", "mega", "--pty", (dir / "emu").string(), "--seed", "3"}),
        relay([&] {
          REQUIRE(emu.wait_stdout_contains("\"listening\"", 20s));
          std::vector<std::string> args = {bin("gaitlab-faultlink"), "--node", (dir / "emu").string(), "--pty",
                                           (dir / "host").string(), "--seed", "5", "--trace",
                                           (dir / "trace.jsonl").string()};
          args.insert(args.end(), faults.begin(), faults.end());
          return args;
        }()) {
    REQUIRE(relay.wait_stdout_contains("\"listening\"", 20s));
  }
  fs::path host() const { return dir / "host"; }
  // Stops the relay the way a user does; it prints its counters and exits 0.
  json stop_relay() {
    relay.signal(SIGTERM);
    REQUIRE(relay.wait_exit(20s) == 0);
    const auto counters = events_of(relay.out(), "counters");
    REQUIRE_FALSE(counters.empty());  // the last one is the exit's
    return counters.back();
  }

  fs::path dir;
  ChildProcess emu;
  ChildProcess relay;
};

// What the host meant and what the node did, from the relay's trace of both sides as their senders
// wrote them (before any fault): every JOINT_COMMAND the host sent fresh (not flagged as a
// retransmission) must move the joints once - its relative offsets added once, clamped to the
// joint limits of CAPABILITIES - and every SENSOR_SAMPLE the node sent must show the positions
// after exactly the fresh commands up to the one it answers.
struct MoveAudit {
  int64_t fresh_moves = 0;    // fresh JOINT_COMMANDs that move a joint
  int64_t retransmits = 0;
  int64_t samples_checked = 0;
  int64_t samples_wrong = 0;
  int64_t first_command_us = -1, last_command_us = -1;  // on the relay's clock
  std::vector<int> expected, last_sample;
};

MoveAudit audit_moves(const fs::path& trace) {
  MoveAudit a;
  std::vector<std::pair<int, int>> limits;
  std::map<int, std::vector<int>> after_seq;
  int last_fresh_seq = -1;
  for (const json& l : read_jsonl(trace)) {
    const std::string type = l["type"];
    if (type == "capabilities" && limits.empty()) {
      for (const json& j : l["joints"]) limits.emplace_back(j["min"].get<int>(), j["max"].get<int>());
      a.expected.assign(limits.size(), 0);  // the emulated Mega starts at its home position
    } else if (type == "joint_command") {
      if (limits.empty()) FAIL("a JOINT_COMMAND before any CAPABILITIES in " << trace);
      if (a.first_command_us < 0) a.first_command_us = l["t_us"].get<int64_t>();
      a.last_command_us = l["t_us"].get<int64_t>();
      // The host has one command out at a time, so a retransmission repeats the command before
      // it - unless the first copy never reached the relay (written into a pty an unplug closed):
      // then this copy is the first the node can see, and it must move.
      const int seq = l["seq"].get<int>();
      const bool repeats = last_fresh_seq == seq;
      if (l["retransmit"].get<bool>()) ++a.retransmits;
      if (l["retransmit"].get<bool>() && repeats) continue;
      last_fresh_seq = seq;
      const auto targets = l["targets"].get<std::vector<int>>();
      const bool relative = l["mode"] == "relative_steps";
      bool moves = false;
      for (size_t j = 0; j < limits.size() && j < targets.size(); ++j) {
        moves = moves || targets[j] != 0;
        const int want = relative ? a.expected[j] + targets[j] : targets[j];
        a.expected[j] = std::clamp(want, limits[j].first, limits[j].second);
      }
      if (moves) ++a.fresh_moves;
      after_seq[seq] = a.expected;
    } else if (type == "sensor_sample") {
      a.last_sample = l["positions"].get<std::vector<int>>();
      const auto it = after_seq.find(l["command_seq"].get<int>());
      if (it == after_seq.end()) continue;
      ++a.samples_checked;
      if (it->second != a.last_sample) ++a.samples_wrong;
    }
  }
  return a;
}

struct TrainResult {
  int64_t total_steps = 0;
  MoveAudit audit;
  json counters;
};

// hostd trains DQN on the Mega through the relay for `steps` and must finish; the audit and the
// relay's counters come back for the fault's own checks.
TrainResult train_through(const std::string& name, std::vector<std::string> faults, int steps) {
  const fs::path dir = fresh_dir("gaitlab-faultlink", name);
  Rig rig(dir, std::move(faults));
  ChildProcess train({bin("hostd"), "train", "--robot", "mega", "--learner", "dqn", "--port", rig.host().string(),
                      "--steps", std::to_string(steps), "--seed", "3", "--quiet", "--run-dir", (dir / "runs").string()});
  const auto code = train.wait_exit(180s);
  INFO("hostd: " << train.err());
  if (code != 0) {
    // How far it got, for the report: a slow run and a stuck one read differently here.
    const MoveAudit so_far = audit_moves(dir / "trace.jsonl");
    FAIL("hostd exit " << (code ? std::to_string(*code) : "none within 180 s") << " after " << so_far.fresh_moves
                       << " moves and " << so_far.retransmits << " retransmissions");
  }
  TrainResult r;
  r.counters = rig.stop_relay();
  const fs::path run = fs::directory_iterator(dir / "runs")->path();
  const json checkpoint = json::parse(std::ifstream(run / "checkpoints" / "latest.json"));
  r.total_steps = checkpoint["loop"]["total_steps"].get<int64_t>();
  r.audit = audit_moves(dir / "trace.jsonl");
  CHECK(r.total_steps >= steps);
  // One fresh command per training step: a step the host re-sent went out flagged.
  CHECK(r.audit.fresh_moves == r.total_steps);
  CHECK(r.audit.samples_checked >= r.total_steps);
  CHECK(r.audit.samples_wrong == 0);
  CHECK(r.audit.last_sample == r.audit.expected);
  fs::remove_all(dir);
  return r;
}

}  // namespace

TEST_CASE("the move audit finds a relative move that ran twice and one that went out twice unflagged") {
  const fs::path dir = fresh_dir("gaitlab-faultlink", "audit");
  const std::string caps =
      R"({"type":"capabilities","joints":[{"min":-400,"max":400},{"min":-400,"max":400}]})";
  auto cmd = [](int seq, bool retransmit, int delta) {
    return json{{"type", "joint_command"}, {"t_us", 0}, {"seq", seq}, {"retransmit", retransmit}, {"mode", "relative_steps"},
                {"targets", {delta, 0}}}.dump();
  };
  auto sample = [](int seq, int p0) {
    return json{{"type", "sensor_sample"}, {"command_seq", seq}, {"positions", {p0, 0}}}.dump();
  };
  // Sent, answered, re-sent flagged and answered again without moving: right.
  std::ofstream(dir / "once.jsonl") << caps << '\n' << cmd(4, false, 10) << '\n' << sample(4, 10) << '\n'
                                    << cmd(4, true, 10) << '\n' << sample(4, 10) << '\n';
  const MoveAudit once = audit_moves(dir / "once.jsonl");
  CHECK(once.samples_wrong == 0);
  CHECK(once.fresh_moves == 1);
  CHECK(once.retransmits == 1);
  CHECK(once.last_sample == once.expected);
  // The node moved again for the flagged retransmission.
  std::ofstream(dir / "twice.jsonl") << caps << '\n' << cmd(4, false, 10) << '\n' << sample(4, 10) << '\n'
                                     << cmd(4, true, 10) << '\n' << sample(4, 20) << '\n';
  const MoveAudit twice = audit_moves(dir / "twice.jsonl");
  CHECK(twice.samples_wrong == 1);
  CHECK(twice.last_sample != twice.expected);
  // The host re-sent a step as a fresh command: one step, two fresh moves.
  std::ofstream(dir / "unflagged.jsonl") << caps << '\n' << cmd(4, false, 10) << '\n' << cmd(5, false, 10) << '\n'
                                         << sample(5, 20) << '\n';
  CHECK(audit_moves(dir / "unflagged.jsonl").fresh_moves == 2);
  // The first copy was lost before the relay saw it; the retransmission is the move.
  std::ofstream(dir / "first-lost.jsonl") << caps << '\n' << cmd(4, false, 10) << '\n' << sample(4, 10) << '\n'
                                          << cmd(5, true, 10) << '\n' << sample(5, 20) << '\n';
  const MoveAudit first_lost = audit_moves(dir / "first-lost.jsonl");
  CHECK(first_lost.fresh_moves == 2);
  CHECK(first_lost.samples_wrong == 0);
  fs::remove_all(dir);
}

TEST_CASE("gaitlab-faultlink answers --help and exits 2 naming a bad flag's value") {
  for (const auto& args : std::vector<std::vector<std::string>>{{bin("gaitlab-faultlink"), "--help"},
                                                                 {bin("gaitlab-faultlink"), "bench", "--help"}}) {
    ChildProcess p(args);
    REQUIRE(p.wait_exit(10s) == 0);
    CHECK_THAT(p.out(), Catch::Contains("--"));
  }
  const fs::path dir = fresh_dir("gaitlab-faultlink", "badflags");
  std::ofstream(dir / "schedule.txt") << "# a step in the delay\n1:delay=400\n2:pause,for=x\n";
  const std::string node = (dir / "no-node").string(), pty = (dir / "host").string();
  const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> cases = {
      {{"--node", node, "--pty", pty, "--drop", "1.5"}, {"--drop", "1.5", "0..1"}},
      {{"--node", node, "--pty", pty, "--flip", "nan"}, {"--flip", "nan"}},
      {{"--node", node, "--pty", pty, "--dup", "-0.1"}, {"--dup", "-0.1"}},
      {{"--node", node, "--pty", pty, "--delay-ms", "99999"}, {"--delay-ms", "99999"}},
      {{"--node", node, "--pty", pty, "--drop", "lots"}, {"--drop", "lots"}},
      {{"--node", node, "--pty", pty, "--at", "3:unplug"}, {"3:unplug", "duration"}},
      {{"--node", node, "--pty", pty, "--at", "3:wobble=2"}, {"wobble"}},
      {{"--node", node, "--pty", pty, "--schedule", (dir / "schedule.txt").string()}, {"schedule.txt:3", "'x'"}},
      {{"--node", node, "--pty", pty, "--schedule", dir.string()}, {"--schedule", dir.string()}},
      {{"--node", node, "--pty", pty, "--seed", "-1"}, {"--seed", "-1"}},
      {{"--node", node, "--listen", "tcp://127.0.0.1:99999"}, {"99999"}},
      {{"--node", node, "--listen", "127.0.0.1:80"}, {"127.0.0.1:80", "tcp://"}},
      {{"--node", node}, {"--pty", "--listen"}},
      {{"--node", node, "--pty", pty, "--listen", "tcp://127.0.0.1:0"}, {"--pty", "--listen"}},
      {{"--pty", pty}, {"--node"}},
      {{"--node", node, "--pty", pty, "--warp", "9"}, {"--warp"}},
      {{"bench", "--steps", "0"}, {"--steps", "0"}},
      {{"bench", "--rate", "2"}, {"--rate", "2"}},
  };
  for (const auto& [extra, mentions] : cases) {
    std::vector<std::string> args = {bin("gaitlab-faultlink")};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess p(args);
    const auto code = p.wait_exit(20s);
    INFO(extra.back() << " -> " << p.err());
    CHECK(code == 2);
    for (const auto& m : mentions) CHECK_THAT(p.err(), Catch::Contains(m));
  }
  // A node that is not there is the world's fault, not the command line's: exit 1 naming it.
  ChildProcess missing({bin("gaitlab-faultlink"), "--node", node, "--pty", pty});
  REQUIRE(missing.wait_exit(20s) == 1);
  CHECK_THAT(missing.err(), Catch::Contains(node));
  CHECK_FALSE(fs::exists(pty));
  fs::remove_all(dir);
}

TEST_CASE("a clean relay carries hostd probe, prints its counters on SIGUSR1 and at SIGTERM, and exits 0") {
  const fs::path dir = fresh_dir("gaitlab-faultlink", "clean");
  Rig rig(dir, {});
  ChildProcess probe({bin("hostd"), "probe", "--port", rig.host().string(), "--json"});
  REQUIRE(probe.wait_exit(20s) == 0);
  CHECK(json::parse(probe.out())["capabilities"]["robot"] == "mega");
  rig.relay.signal(SIGUSR1);
  REQUIRE(rig.relay.wait_stdout_contains("\"counters\"", 10s));
  const json c = rig.stop_relay();
  CHECK(c["to_node"]["bytes_in"].get<int>() > 0);
  CHECK(c["to_node"]["bytes_in"] == c["to_node"]["bytes_out"]);
  CHECK(c["to_host"]["dropped"] == 0);
  CHECK(c["to_node"]["sent_frames"]["hellos"].get<int>() >= 1);
  CHECK(events_of(rig.relay.out(), "exit").at(0)["signal"] == "SIGTERM");
  CHECK_FALSE(fs::exists(rig.host()));  // the symlink goes with the relay
  fs::remove_all(dir);
}

TEST_CASE("training completes through 1 % byte loss and no relative move runs twice") {
  const TrainResult r = train_through("drop", {"--drop", "0.01"}, 400);
  CHECK(r.counters["to_node"]["dropped"].get<int>() + r.counters["to_host"]["dropped"].get<int>() > 50);
}

TEST_CASE("training completes through 1 % bit flips and no relative move runs twice") {
  const TrainResult r = train_through("flip", {"--flip", "0.01"}, 400);
  CHECK(r.counters["to_node"]["flipped"].get<int>() + r.counters["to_host"]["flipped"].get<int>() > 50);
}

TEST_CASE("training completes through 1 % byte duplication and no relative move runs twice") {
  const TrainResult r = train_through("dup", {"--dup", "0.01"}, 400);
  CHECK(r.counters["to_node"]["duplicated"].get<int>() + r.counters["to_host"]["duplicated"].get<int>() > 50);
}

TEST_CASE("training completes through a 400 ms one-way delay and no relative move runs twice") {
  // Every step waits a whole 800 ms round trip.
  const TrainResult r = train_through("delay", {"--delay-ms", "400"}, 30);
  CHECK(r.counters["to_node"]["delayed"] == r.counters["to_node"]["bytes_in"]);
}

TEST_CASE("training completes through a 400 ms delay that starts mid-run and no relative move runs twice") {
  // Clean for 2 s, then 400 ms each way for 3 s, then clean again: the host meets a round trip
  // hundreds of times longer than the one it measured, and then the old one. 4000 steps cannot
  // finish before 2 s (an idle machine does ~1000/s) and need the clean end on a loaded one.
  const TrainResult r = train_through("delay-step", {"--at", "2:delay=400,for=3"}, 4000);
  const json& to_node = r.counters["to_node"];
  CHECK(to_node["delayed"].get<int>() > 0);
  CHECK(to_node["delayed"].get<int>() < to_node["bytes_in"].get<int>());
  CHECK(r.audit.first_command_us < 2000000);
  CHECK(r.audit.last_command_us > 5000000);
}

TEST_CASE("training survives a 0.5 s unplug mid-run and no relative move runs twice") {
  // hostd sees its port vanish, re-opens it once it is back and carries on.
  // From 2 s, when hostd has long been training, to 2.5 s; 6000 steps take longer on any machine.
  const TrainResult r = train_through("unplug-train", {"--at", "2:unplug,for=0.5"}, 6000);
  CHECK(r.counters["unplugs"] == 1);
  CHECK(r.audit.first_command_us < 2000000);
  CHECK(r.audit.last_command_us > 2500000);
  CHECK(r.counters["to_host"]["unplug_lost"].get<int>() + r.counters["to_node"]["unplug_lost"].get<int>() > 0);
}

TEST_CASE("an unplug takes the host's pty away for its window and offers it again at the same path") {
  const fs::path dir = fresh_dir("gaitlab-faultlink", "unplug");
  std::ofstream(dir / "schedule.txt") << "# the cable is pulled for 1.5 s\n\n  1:unplug,for=1.5  \n";
  Rig rig(dir, {"--schedule", (dir / "schedule.txt").string()});
  // hostd holds the port open, as during a run: the unplug must reach it as a hang-up.
  const int held = ::open(rig.host().c_str(), O_RDWR | O_NOCTTY);
  REQUIRE(held >= 0);
  REQUIRE(rig.relay.wait_stdout_contains("\"unplugged\"", 20s));
  CHECK_FALSE(fs::exists(rig.host()));
  char byte = 0;
  CHECK(::read(held, &byte, 1) <= 0);  // EIO or end of file: the port is gone
  ::close(held);
  REQUIRE(rig.relay.wait_stdout_contains("\"replugged\"", 20s));
  CHECK(fs::exists(rig.host()));
  ChildProcess probe({bin("hostd"), "probe", "--port", rig.host().string(), "--json"});
  REQUIRE(probe.wait_exit(20s) == 0);
  const json c = rig.stop_relay();
  CHECK(c["unplugs"] == 1);
  const auto starts = events_of(rig.relay.out(), "fault_start");
  REQUIRE(starts.size() == 1);
  CHECK(starts[0]["fault"] == "unplug");
  CHECK(events_of(rig.relay.out(), "fault_end").size() == 1);
  fs::remove_all(dir);
}

TEST_CASE("the relay exits 1 naming the node when the node goes away, with its counters") {
  const fs::path dir = fresh_dir("gaitlab-faultlink", "nodegone");
  Rig rig(dir, {});
  rig.emu.signal(SIGTERM);
  REQUIRE(rig.emu.wait_exit(20s) == 0);
  REQUIRE(rig.relay.wait_exit(20s) == 1);
  CHECK_THAT(rig.relay.err(), Catch::Contains((dir / "emu").string()) && Catch::Contains("gone"));
  CHECK(events_of(rig.relay.out(), "counters").size() == 1);
  CHECK_FALSE(fs::exists(rig.host()));
  fs::remove_all(dir);
}

TEST_CASE("two relays chained over TCP carry hostd probe: one listens, the other connects as its node") {
  const fs::path dir = fresh_dir("gaitlab-faultlink", "tcp");
  ChildProcess emu({bin("gaitlab-emu"), "--robot", "mega", "--pty", (dir / "emu").string()});
  REQUIRE(emu.wait_stdout_contains("\"listening\"", 20s));
  ChildProcess server({bin("gaitlab-faultlink"), "--node", (dir / "emu").string(), "--listen", "tcp://127.0.0.1:0"});
  REQUIRE(server.wait_stdout_contains("\"listening\"", 20s));
  const std::string url = events_of(server.out(), "listening").at(0)["listen"];
  CHECK_THAT(url, Catch::StartsWith("tcp://127.0.0.1:") && !Catch::EndsWith(":0"));
  ChildProcess client({bin("gaitlab-faultlink"), "--node", url, "--pty", (dir / "host").string(), "--delay-ms", "20"});
  REQUIRE(client.wait_stdout_contains("\"listening\"", 20s));
  ChildProcess probe({bin("hostd"), "probe", "--port", (dir / "host").string(), "--json"});
  REQUIRE(probe.wait_exit(20s) == 0);
  CHECK(json::parse(probe.out())["capabilities"]["joint_count"] == 6);
  CHECK(events_of(server.out(), "client").at(0)["action"] == "accepted");
  client.signal(SIGINT);
  REQUIRE(client.wait_exit(20s) == 0);
  server.signal(SIGINT);
  REQUIRE(server.wait_exit(20s) == 0);
  fs::remove_all(dir);
}
