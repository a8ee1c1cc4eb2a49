// hostd against the real brat-node over TCP on 127.0.0.1: the shared secret and the take-over as
// the operator meets them (hostd probe --secret-file / --take-over), and what hostd says when it
// is refused.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/frame.hpp"
#include "tests/pi/live_rig.hpp"

using namespace gaitlab;
using namespace gaitlab::test::pi_rig;
using namespace std::chrono_literals;

namespace {

std::string secret_file(const std::string& name, const std::string& secret) {
  const auto dir = test::fresh_dir("gaitlab-test-pi-hostd", name);
  const std::string path = (dir / "secret").string();
  std::ofstream(path) << secret << "\n";
  ::chmod(path.c_str(), 0600);
  return path;
}

struct Probe {
  int exit_code;
  std::string out;
  std::string err;
};

Probe probe(const BratNodeRig& rig, std::vector<std::string> extra) {
  std::vector<std::string> args = {test::bin("hostd"), "probe", "--port",
                                   "tcp://127.0.0.1:" + std::to_string(rig.port()), "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  test::ChildProcess p(args);
  const auto code = p.wait_exit(30s);
  REQUIRE(code.has_value());
  return {*code, p.out(), p.err()};
}

}  // namespace

TEST_CASE("hostd probe with brat-node's secret file gets a session, without it or with another it is refused",
          "[pi][binary][hostd]") {
  const std::string secret = "the BRAT's own secret";
  BratNodeRig rig("hostd-secret", {"--secret-file", secret_file("node", secret)});

  const Probe good = probe(rig, {"--secret-file", secret_file("host", secret)});
  CHECK(good.exit_code == 0);
  CHECK(good.out.find("\"capabilities\"") != std::string::npos);

  const Probe none = probe(rig, {});
  CHECK(none.exit_code == 1);
  CHECK(none.err.find("wrong or missing shared secret") != std::string::npos);

  const Probe wrong = probe(rig, {"--secret-file", secret_file("wrong", "not the secret")});
  CHECK(wrong.exit_code == 1);
  CHECK(wrong.err.find("wrong or missing shared secret") != std::string::npos);
  CHECK(rig.wait_log("wrong auth"));
}

TEST_CASE("hostd probe while another host drives the robot names it, with --take-over it takes the robot",
          "[pi][binary][hostd]") {
  BratNodeRig rig("hostd-in-use");
  Host owner(rig.connect());
  owner.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 1, 0, {}});
  proto::Capabilities caps{};
  REQUIRE(owner.receive(caps, 5s));
  // The owner's heartbeats keep its session up while hostd runs: a thread, since the owner must not
  // fall silent for the node's 250 ms watchdog meanwhile. It ignores send errors: the take-over
  // closes its connection.
  uint8_t beat_wire[proto::kMaxWireFrame];
  proto::FrameWriter beat_tx;
  const size_t beat_len = beat_tx.write(proto::Heartbeat{}, beat_wire, sizeof beat_wire);
  std::atomic<bool> stop{false};
  std::thread beat([&] {
    while (!stop) {
      (void)!::send(owner.fd(), beat_wire, beat_len, MSG_NOSIGNAL);
      std::this_thread::sleep_for(20ms);  // the owner's heartbeat period
    }
  });
  const Probe refused = probe(rig, {});
  CHECK(refused.exit_code == 1);
  CHECK(refused.err.find("the robot is in use by 127.0.0.1:") != std::string::npos);

  const Probe taker = probe(rig, {"--take-over"});
  CHECK(taker.exit_code == 0);
  CHECK(rig.wait_log("taken over by 127.0.0.1:"));
  stop = true;
  beat.join();
  CHECK(owner.wait_closed(5s));
}
