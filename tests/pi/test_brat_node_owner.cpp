// Who drives the robot (docs/brat.md): the real brat-node over TCP on 127.0.0.1 serves one owning
// host session; another client is refused with NACK in_use, a take-over is explicit, a shared
// secret keeps strangers from moving servos. Every wait is for an event (a frame, a close, a log
// line) with a deadline only as a safety net.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "common/hmac_sha256.hpp"
#include "tests/pi/live_rig.hpp"

using namespace gaitlab;
using namespace gaitlab::test::pi_rig;
using namespace std::chrono_literals;

namespace {

proto::Hello hello(uint32_t nonce, uint8_t flags = 0) {
  return proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, nonce, flags, {}};
}

// HELLO answered by CAPABILITIES; with a secret, answering the challenge of the HEARTBEAT the
// connection heard first.
proto::Capabilities start_session(Host& host, uint32_t nonce, uint8_t flags = 0, const std::string& secret = "") {
  proto::Hello h = hello(nonce, flags);
  if (!secret.empty()) {
    proto::Heartbeat hb{};
    REQUIRE(host.receive(hb, 5s));
    REQUIRE(hb.challenge != 0);
    hello_auth(reinterpret_cast<const uint8_t*>(secret.data()), secret.size(), hb.challenge, nonce, h.auth);
  }
  host.send(h);
  proto::Capabilities caps{};
  REQUIRE(host.receive(caps, 5s));
  CHECK(caps.nonce_echo == nonce);
  return caps;
}

proto::JointCommand pose(int16_t l_hip_us) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.duration_ms = 20;
  cmd.count = 6;
  for (int i = 0; i < 6; ++i) cmd.targets[i] = 1500;
  cmd.targets[0] = l_hip_us;
  return cmd;
}

// The command reaches the servos: the sample reports the pose and the controller saw the move.
void moves(Host& host, const BratNodeRig& rig, int16_t l_hip_us) {
  host.send(pose(l_hip_us));
  proto::SensorSample sample{};
  REQUIRE(host.receive(sample, 5s));
  CHECK(sample.positions[0] == l_hip_us);
  CHECK(rig.controller().wait_line("#16P" + std::to_string(l_hip_us) +
                                       "#17P1500#18P1500#2P1500#1P1500#0P1500T20\r",
                                   2s));
}

bool any_line_contains(const BratNodeRig& rig, const std::string& text) {
  for (const std::string& l : rig.controller().lines()) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

uint16_t local_port(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

// A private secret file (mode 0600) in the test's own directory.
std::string write_secret(const std::string& name, const std::string& secret, mode_t mode = 0600) {
  const auto dir = test::fresh_dir("gaitlab-test-pi", name);
  const std::string path = (dir / "secret").string();
  std::ofstream(path) << secret << "\n";
  ::chmod(path.c_str(), mode);
  return path;
}

}  // namespace

TEST_CASE("a second client's HELLO gets in_use naming the owner while the first keeps its session and motion",
          "[pi][binary][owner]") {
  BratNodeRig rig("owner-in-use");
  Host owner(rig.connect());
  (void)start_session(owner, 1);
  moves(owner, rig, 1600);

  Host second(rig.connect());
  second.send(hello(2));
  proto::Nack nack{};
  REQUIRE(second.receive(nack, 5s));
  CHECK(nack.status == proto::Status::InUse);
  CHECK(nack.owner_addr == 0x7F000001u);
  CHECK(nack.owner_port == local_port(owner.fd()));
  CHECK(second.wait_closed(5s));
  CHECK(rig.wait_log("the robot is in use by 127.0.0.1:" + std::to_string(local_port(owner.fd()))));

  moves(owner, rig, 1650);
  CHECK(rig.node().err().find("link timeout") == std::string::npos);
}

TEST_CASE("a client that connects over and over cannot end the owner's session", "[pi][binary][owner]") {
  // The intruder reconnected every 300 ms and ended a training run within 2 s; here it
  // reconnects as fast as it is refused, ten times, while the owner keeps its heartbeat going.
  BratNodeRig rig("owner-reconnect");
  Host owner(rig.connect());
  (void)start_session(owner, 1);
  for (int i = 0; i < 10; ++i) {
    owner.send(proto::Heartbeat{});
    Host intruder(rig.connect());
    intruder.send(hello(100 + static_cast<uint32_t>(i)));
    proto::Nack nack{};
    REQUIRE(intruder.receive(nack, 5s));
    CHECK(nack.status == proto::Status::InUse);
  }
  moves(owner, rig, 1620);
  CHECK(rig.node().err().find("link timeout") == std::string::npos);
  CHECK(rig.node().err().find("taken over") == std::string::npos);
}

TEST_CASE("a take-over starts a fresh session and the old owner's connection is closed", "[pi][binary][owner]") {
  BratNodeRig rig("owner-take-over");
  Host old_owner(rig.connect());
  (void)start_session(old_owner, 1);
  moves(old_owner, rig, 1600);

  Host taker(rig.connect());
  const proto::Capabilities caps = start_session(taker, 2, proto::kHelloTakeOver);
  CHECK(caps.joint_count == 6);
  CHECK(old_owner.wait_closed(5s));
  CHECK(rig.wait_log("session of 127.0.0.1:" + std::to_string(local_port(old_owner.fd())) +
                     " taken over by 127.0.0.1:" + std::to_string(local_port(taker.fd()))));
  moves(taker, rig, 1700);
}

TEST_CASE("with a secret, a missing or wrong auth gets unauthorized and no motion, the right one a session",
          "[pi][binary][owner]") {
  const std::string secret = "brat secret 7";
  BratNodeRig rig("owner-secret", {"--secret-file", write_secret("owner-secret", secret)});
  CHECK(rig.wait_log("HELLOs authenticated with"));

  Host stranger(rig.connect());
  stranger.send(hello(1));  // no auth at all
  stranger.send(pose(1666));
  proto::Nack nack{};
  REQUIRE(stranger.receive(nack, 5s));
  CHECK(nack.status == proto::Status::Unauthorized);
  CHECK(stranger.wait_closed(5s));
  CHECK(rig.wait_log("refused HELLO from 127.0.0.1:" + std::to_string(local_port(stranger.fd()))));

  Host guesser(rig.connect());
  proto::Heartbeat hb{};
  REQUIRE(guesser.receive(hb, 5s));
  proto::Hello h = hello(2);
  const std::string wrong = "brat secret 8";
  hello_auth(reinterpret_cast<const uint8_t*>(wrong.data()), wrong.size(), hb.challenge, 2, h.auth);
  guesser.send(h);
  guesser.send(pose(1677));
  nack = {};
  REQUIRE(guesser.receive(nack, 5s));
  CHECK(nack.status == proto::Status::Unauthorized);
  CHECK(rig.wait_log("wrong auth"));

  Host owner(rig.connect());
  (void)start_session(owner, 3, 0, secret);
  moves(owner, rig, 1600);
  // The node's own HEARTBEATs carry the owner's challenge, so a HELLO again on this connection
  // answers it like the first one did.
  proto::Heartbeat node_hb{};
  REQUIRE(owner.receive(node_hb, 5s));
  CHECK(node_hb.state == proto::NodeState::Ready);
  REQUIRE(node_hb.challenge != 0);
  proto::Hello again = hello(4);
  hello_auth(reinterpret_cast<const uint8_t*>(secret.data()), secret.size(), node_hb.challenge, 4, again.auth);
  owner.send(again);
  proto::Capabilities caps{};
  REQUIRE(owner.receive(caps, 5s));
  CHECK(caps.nonce_echo == 4u);
  // The node serves frames in order: had either refused command run, the controller saw it first.
  CHECK_FALSE(any_line_contains(rig, "P1666"));
  CHECK_FALSE(any_line_contains(rig, "P1677"));
}

TEST_CASE("the previous client's half frame does not cost the next client its first HELLO",
          "[pi][binary][owner]") {
  BratNodeRig rig("owner-half-frame");
  {
    Host leaver(rig.connect());
    (void)start_session(leaver, 1);
    uint8_t wire[proto::kMaxWireFrame];
    proto::FrameWriter w;
    const size_t n = w.write(pose(1600), wire, sizeof wire);
    leaver.send_raw(wire, n / 2);
  }
  REQUIRE(rig.wait_log("closed the connection"));
  Host next(rig.connect());
  next.send(hello(2));
  proto::Capabilities caps{};
  REQUIRE(next.receive(caps, 5s));
  CHECK(caps.nonce_echo == 2u);
}

TEST_CASE("a client that set HeartbeatTimeoutMs and left does not weaken the next session's watchdog",
          "[pi][binary][owner]") {
  BratNodeRig rig("owner-watchdog");
  {
    Host careless(rig.connect());
    (void)start_session(careless, 1);
    careless.send(proto::ConfigSet{proto::ConfigKey::HeartbeatTimeoutMs, 5000});
    proto::ConfigValue reply{};
    REQUIRE(careless.receive(reply, 5s));
  }
  REQUIRE(rig.wait_log("closed the connection"));
  Host next(rig.connect());
  const proto::Capabilities caps = start_session(next, 2);
  CHECK(caps.heartbeat_timeout_ms == 250);
  moves(next, rig, 1600);
  // Now silent: the default watchdog fires, not a 5 s one.
  REQUIRE(rig.wait_log("link timeout", 5s));
  proto::Fault fault{};
  REQUIRE(next.receive(fault, 1s));
  CHECK(fault.code == proto::FaultCode::LinkTimeout);
  CHECK(fault.detail < 1000);
}
