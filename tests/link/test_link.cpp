#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <functional>
#include <thread>

#include "fake_board.hpp"
#include "raw_pty.hpp"
#include "sim_rig.hpp"
#include "host/link/session.hpp"
#include "host/link/transport.hpp"

namespace gaitlab::test {
uint32_t output_baud_of(int fd);
}

namespace {

using namespace std::chrono_literals;
using gaitlab::host::LinkError;
using gaitlab::host::Session;
using gaitlab::host::SessionOptions;
using gaitlab::test::BoardScript;
using gaitlab::test::FdBoard;
using gaitlab::test::HelloReply;
using gaitlab::test::SimRig;
using gaitlab::test::idle_until;
namespace proto = gaitlab::proto;
using Clock = std::chrono::steady_clock;

using Pty = gaitlab::test::RawPty;

SessionOptions quick_options() {
  SessionOptions o;
  o.first_heartbeat_wait = 300ms;
  o.hello_timeout = 150ms;
  o.command_timeout = 500ms;
  o.hello_attempts = 2;
  return o;
}

// Polls `done` until it holds or `limit` passes: only for the tests of real ports, whose far end
// runs on its own thread and the wall clock; the limits are generous, never a measured window.
bool eventually(const std::function<bool()>& done, std::chrono::milliseconds limit) {
  const auto deadline = Clock::now() + limit;
  while (Clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return done();
}

proto::JointCommand three_joint_command() {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteSteps;
  cmd.count = 3;
  cmd.targets[0] = 100;
  cmd.targets[1] = -250;
  cmd.targets[2] = 7;
  return cmd;
}

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(v));
  return buf;
}

}  // namespace

TEST_CASE("250000 baud is accepted on a pty and reads back through TCGETS2", "[link][serial]") {
  Pty pty;
  auto transport = gaitlab::host::open_transport(pty.name, 250000);
  CHECK(transport->describe() == "serial " + pty.name + " @ 250000");
  const int fd = ::open(pty.name.c_str(), O_RDWR | O_NOCTTY);
  REQUIRE(fd >= 0);
  CHECK(gaitlab::test::output_baud_of(fd) == 250000u);
  ::close(fd);
}

TEST_CASE("bytes cross the pty both ways and a read times out when none come", "[link][serial]") {
  Pty pty;
  auto transport = gaitlab::host::open_transport(pty.name);
  const uint8_t out[] = {0x01, 0x00, 0x0a, 0x0d, 0xff};  // raw: no CR/LF translation
  transport->write(out, sizeof out);
  uint8_t got[8] = {};
  size_t n = 0;
  const auto deadline = Clock::now() + 1s;
  while (n < sizeof out && Clock::now() < deadline) {
    const ssize_t r = ::read(pty.master, got + n, sizeof got - n);
    if (r > 0) n += static_cast<size_t>(r);
  }
  REQUIRE(n == sizeof out);
  CHECK(std::equal(out, out + sizeof out, got));

  uint8_t in[4];
  const auto t0 = Clock::now();
  CHECK(transport->read_some(in, sizeof in, 50ms) == 0);
  CHECK(Clock::now() - t0 >= 45ms);  // a lower bound only: a loaded machine may wait longer
  REQUIRE(::write(pty.master, "\x42\x00", 2) == 2);
  CHECK(transport->read_some(in, sizeof in, 500ms) >= 1);
  CHECK(in[0] == 0x42);
}

TEST_CASE("opening a missing port names it", "[link][serial]") {
  const std::string path = "/dev/ttyGAITLAB_missing_42";
  try {
    gaitlab::host::open_transport(path);
    FAIL("open_transport succeeded on a missing port");
  } catch (const LinkError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::Contains(path));
    CHECK_THAT(msg, Catch::Contains("no such port"));
  }
}

TEST_CASE("a malformed tcp port is rejected with the bad value", "[link][tcp]") {
  CHECK_THROWS_WITH(gaitlab::host::open_transport("tcp://127.0.0.1:notaport"),
                    Catch::Contains("notaport"));
  CHECK_THROWS_WITH(gaitlab::host::open_transport("tcp://127.0.0.1"), Catch::Contains("tcp://host:port"));
}

// --- the session over real ports, on the wall clock (its reader thread) ---------------------------

TEST_CASE("a session over a real pty handshakes, commands and beats on the wall clock", "[link][session][serial]") {
  Pty pty;
  BoardScript script;
  script.heartbeat_timeout_ms = 300;
  FdBoard fd_board(pty.master, false, script);
  auto session = Session::open(gaitlab::host::open_transport(pty.name), quick_options());
  CHECK_FALSE(session->clock().lockstep());
  CHECK(session->capabilities().heartbeat_timeout_ms == 300);
  CHECK(session->describe() == "serial " + pty.name + " @ 250000");
  CHECK(session->command(three_joint_command()).positions == std::vector<int16_t>{100, -250, 7});
  const int before = fd_board.board().host_heartbeats;
  CHECK(eventually([&] { return fd_board.board().host_heartbeats - before >= 4; }, 10s));
  CHECK(eventually([&] { return session->stats().heartbeats_rx >= 4; }, 10s));
  CHECK(session->alive());
}

TEST_CASE("the TCP transport carries a session over a loopback socket", "[link][tcp]") {
  namespace asio = boost::asio;
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
  const uint16_t port = acceptor.local_endpoint().port();
  auto transport = gaitlab::host::open_transport("tcp://127.0.0.1:" + std::to_string(port));
  CHECK(transport->describe() == "tcp 127.0.0.1:" + std::to_string(port));
  asio::ip::tcp::socket peer = acceptor.accept();
  FdBoard board(peer.native_handle(), true, BoardScript{});
  auto session = Session::open(std::move(transport), quick_options());
  CHECK(session->capabilities().robot == proto::RobotKind::Mega);
  const gaitlab::host::RobotSample s = session->command(three_joint_command());
  CHECK(s.positions == std::vector<int16_t>{100, -250, 7});
}

TEST_CASE("a TCP connection refused names the address", "[link][tcp]") {
  namespace asio = boost::asio;
  asio::io_context io;
  uint16_t port = 0;
  {
    // Bind and release a port so that nothing listens on it.
    asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
    port = acceptor.local_endpoint().port();
  }
  CHECK_THROWS_WITH(gaitlab::host::open_transport("tcp://127.0.0.1:" + std::to_string(port)),
                    Catch::Contains("127.0.0.1:" + std::to_string(port)));
}

TEST_CASE("a vanished real port is re-opened through the factory", "[link][session][serial]") {
  const std::string link = "/tmp/gaitlab-test-link-" + std::to_string(::getpid());
  auto first = std::make_unique<Pty>();
  ::unlink(link.c_str());
  REQUIRE(::symlink(first->name.c_str(), link.c_str()) == 0);
  auto board = std::make_unique<FdBoard>(first->master, false, BoardScript{});
  int opens = 0;
  auto session = Session::open(
      [&] {
        ++opens;
        return gaitlab::host::open_transport(link);
      },
      quick_options());
  CHECK(session->command(three_joint_command()).positions.size() == 3);

  // Unplug: the old pty disappears, a new one appears under the same name.
  board.reset();
  first.reset();
  REQUIRE(eventually([&] { return !session->alive(); }, 10s));
  auto second = std::make_unique<Pty>();
  ::unlink(link.c_str());
  REQUIRE(::symlink(second->name.c_str(), link.c_str()) == 0);
  board = std::make_unique<FdBoard>(second->master, false, BoardScript{});

  const gaitlab::host::RobotSample s = session->command(three_joint_command());
  CHECK(s.positions.size() == 3);
  CHECK(opens == 2);
  CHECK(session->stats().reconnects == 1);
  CHECK(board->board().hellos == 1);
  session.reset();
  board.reset();
  ::unlink(link.c_str());
}

// --- the session in simulated time (SimRig): exact times, no sleeps ------------------------------

TEST_CASE("handshake gets the board's capabilities", "[link][session]") {
  BoardScript script;
  script.heartbeat_timeout_ms = 300;
  SimRig rig(script);
  auto session = rig.open(quick_options());
  CHECK(session->clock().lockstep());
  const proto::Capabilities& caps = session->capabilities();
  CHECK(caps.robot == proto::RobotKind::Mega);
  CHECK(caps.fw_minor == 4);
  CHECK(caps.joint_count == 4);
  CHECK(caps.heartbeat_timeout_ms == 300);
  CHECK(caps.joints[3].max == 1024);
  CHECK(rig.board.hellos == 1);
  CHECK(session->alive());
  CHECK(session->describe() == "sim board");
  // The board's first heartbeat and its CAPABILITIES come at once: no simulated time passed.
  CHECK(rig.ms_since({}) == 0);
}

TEST_CASE("capabilities with the wrong nonce are not accepted", "[link][session]") {
  BoardScript script;
  script.hello = HelloReply::WrongNonce;
  SimRig rig(script);
  try {
    rig.open(quick_options());
    FAIL("a session came up on a stale nonce");
  } catch (const LinkError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("no answer from sim board within 300 ms"));
    CHECK_THAT(std::string(e.what()), Catch::Contains("2 CAPABILITIES with a wrong nonce ignored"));
  }
  CHECK(rig.board.hellos == quick_options().hello_attempts);
}

TEST_CASE("a version-mismatch NACK becomes a LinkError naming both versions", "[link][session]") {
  BoardScript script;
  script.hello = HelloReply::VersionNack;
  script.nack_version = static_cast<uint8_t>(proto::kProtocolVersion + 1);
  script.nack_schema = 0x12345678u;
  SimRig rig(script);
  try {
    rig.open(quick_options());
    FAIL("a session came up despite the version NACK");
  } catch (const LinkError& e) {
    const std::string msg = e.what();
    const std::string board_v = "board speaks protocol v" + std::to_string(script.nack_version) +
                                " (schema 0x12345678)";
    const std::string host_v = "hostd speaks v" + std::to_string(proto::kProtocolVersion) +
                               " (schema " + hex32(proto::kSchemaHash) + ")";
    CHECK_THAT(msg, Catch::Contains(board_v));
    CHECK_THAT(msg, Catch::Contains(host_v));
  }
  CHECK(rig.board.hellos == 1);  // a NACK is an answer: no more attempts
}

TEST_CASE("a command returns the sample whose command_seq matches", "[link][session]") {
  BoardScript script;
  script.stale_sample_first = true;
  SimRig rig(script);
  auto session = rig.open(quick_options());
  for (int i = 1; i <= 3; ++i) {
    proto::JointCommand cmd = three_joint_command();
    cmd.targets[2] = static_cast<int16_t>(i * 11);
    const gaitlab::host::RobotSample s = session->command(cmd);
    CHECK(s.counter == static_cast<uint32_t>(i));  // never the stale sample's 999
    REQUIRE(s.positions.size() == 3);
    CHECK(s.positions[0] == 100);
    CHECK(s.positions[1] == -250);
    CHECK(s.positions[2] == i * 11);
    CHECK(s.moved());
    CHECK(s.accel_g[2] == Approx(1.0));
    CHECK(s.device_time_s == Approx(i * 0.01));
  }
  CHECK(rig.board.commands == 3);
  CHECK(session->stats().last_rtt_ms == 0.0);  // the fake answers within the simulated instant
}

TEST_CASE("a command's round trip is the link's simulated delay", "[link][session]") {
  SimRig rig;
  rig.faults->set_delay(7ms);
  auto session = rig.open(quick_options());
  CHECK(session->stats().rtt_ms == Approx(14.0));  // the HELLO's
  (void)session->command(three_joint_command());
  CHECK(session->stats().last_rtt_ms == Approx(14.0));
}

TEST_CASE("garbage between frames is counted and the command still succeeds", "[link][session]") {
  BoardScript script;
  script.garbage_before_sample = true;
  SimRig rig(script);
  auto session = rig.open(quick_options());
  CHECK(session->stats().bad_frames == 0);
  const gaitlab::host::RobotSample s = session->command(three_joint_command());
  CHECK(s.positions.size() == 3);
  CHECK(session->stats().bad_frames == 3);  // three delimited chunks, none a frame
  CHECK(session->stats().frames_ok >= 2);
}

TEST_CASE("a NACK for a command becomes a LinkError naming the status", "[link][session]") {
  SimRig rig;
  auto session = rig.open(quick_options());
  proto::JointCommand empty{};
  CHECK_THROWS_WITH(session->command(empty),
                    Catch::Contains(proto::status_name(proto::Status::BadJointCount)));
  CHECK(rig.board.commands == 1);  // rejected, not retried
  CHECK(session->command(three_joint_command()).positions.size() == 3);
}

TEST_CASE("heartbeats go out every 25 ms of simulated time exactly while the caller idles 600 ms", "[link][session]") {
  SimRig rig;
  auto session = rig.open(quick_options());
  const int before = rig.board.host_heartbeats;
  session->idle(600ms);
  CHECK(rig.ms_since({}) == 600);
  CHECK(session->stats().heartbeats_tx == 25);  // at 0 ms (with the HELLO), 25, 50, ... 600
  // The one at 600 ms is still on the line: nobody has read since.
  CHECK(rig.board.host_heartbeats - before == 24);
  const auto times = rig.board.host_heartbeat_times();
  REQUIRE(times.size() == 24);
  for (size_t i = 0; i < times.size(); ++i) CHECK(times[i] == gaitlab::host::Clock::time_point(25ms * i));
  CHECK(rig.board.longest_host_gap_ms == 25);  // the board's 250 ms watchdog is far off
  CHECK(session->stats().heartbeats_rx == 13);  // the board's, every 50 ms from 0 to 600 ms
  CHECK(session->alive());
}

TEST_CASE("no answer gives a LinkError after exactly the first-heartbeat wait and the HELLO timeouts", "[link][session]") {
  BoardScript script;
  script.heartbeats = false;
  script.hello = HelloReply::Silent;
  SimRig rig(script);
  const SessionOptions o = quick_options();
  CHECK_THROWS_WITH(rig.open(o), Catch::Contains("no answer from sim board within 600 ms"));
  const auto budget = o.first_heartbeat_wait + o.hello_attempts * o.hello_timeout;
  CHECK(rig.ms_since({}) == budget.count());  // 600 ms
  CHECK(rig.board.hellos == o.hello_attempts);  // HELLO is sent even without a first heartbeat
}

TEST_CASE("a link_timeout FAULT makes the next command re-handshake", "[link][session]") {
  SimRig rig;
  auto session = rig.open(quick_options());
  rig.board.send_fault(proto::FaultCode::LinkTimeout);
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 1ms));
  CHECK(session->stats().last_fault == proto::FaultCode::LinkTimeout);
  CHECK(session->command(three_joint_command()).positions.size() == 3);
  CHECK(rig.board.hellos == 2);
  CHECK(session->stats().reconnects == 1);
  CHECK(session->alive());
}

TEST_CASE("without reconnect a dead link is a LinkError", "[link][session]") {
  SimRig rig;
  SessionOptions o = quick_options();
  o.reconnect = false;
  auto session = rig.open(o);
  rig.board.send_fault(proto::FaultCode::LinkTimeout);
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 1ms));
  CHECK_THROWS_WITH(session->command(three_joint_command()), Catch::Contains("link_timeout"));
  CHECK(rig.board.hellos == 1);
}

TEST_CASE("resume waits for the ACK and closing the session sends ESTOP", "[link][session]") {
  SimRig rig;
  {
    auto session = rig.open(quick_options());
    session->stop();
    session->resume();  // the ESTOP reaches the board before the CLEAR_ESTOP
    CHECK(rig.board.estops == 1);
    CHECK(rig.board.clear_estops == 1);
  }
  rig.wire.deliver();  // nobody reads the line once the session is gone
  CHECK(rig.board.estops == 2);
}

TEST_CASE("a board silent for 3 heartbeat timeouts (1 s at least) is dead and the next command re-handshakes",
          "[link][session]") {
  BoardScript script;
  script.heartbeat_timeout_ms = 100;
  SimRig rig(script);
  auto session = rig.open(quick_options());
  CHECK(session->command(three_joint_command()).positions.size() == 3);
  session->idle(30ms);
  rig.board.mute_heartbeats = true;
  const auto last_beat = rig.board.last_heartbeat_at();
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 2s));
  // Declared within one read slice (10 ms) after 1 s (more than 3 x 100 ms) of silence.
  CHECK(rig.ms_since(last_beat) > 1000);
  CHECK(rig.ms_since(last_beat) <= 1010);
  rig.board.mute_heartbeats = false;
  CHECK(session->command(three_joint_command()).positions.size() == 3);
  CHECK(session->stats().reconnects == 1);
  CHECK(rig.board.hellos == 2);
}

TEST_CASE("a vanished port is re-opened through the factory", "[link][session]") {
  SimRig first;
  SimRig second({}, &first.clock);
  SimRig* plugged = &first;
  int opens = 0;
  auto session = Session::open(
      [&] {
        ++opens;
        return plugged->wire.open();
      },
      quick_options());
  CHECK(session->command(three_joint_command()).positions.size() == 3);
  // Unplug: the old port disappears, a new one appears under the same name.
  first.wire.unplug();
  plugged = &second;
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 1ms));
  CHECK(session->command(three_joint_command()).positions.size() == 3);
  CHECK(opens == 2);
  CHECK(session->stats().reconnects == 1);
  CHECK(second.board.hellos == 1);
}

TEST_CASE("without a factory a vanished port is a LinkError naming the port", "[link][session]") {
  SimRig rig;
  auto session = rig.open(quick_options());
  rig.wire.unplug();
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 1ms));
  try {
    session->command(three_joint_command());
    FAIL("a command succeeded on a vanished port");
  } catch (const LinkError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::Contains("sim board"));
    CHECK_THAT(msg, Catch::Contains("port gone"));
  }
  session->stop();  // best effort on a dead port: must not throw
}

TEST_CASE("config values are read and set, and a refused value names the old one", "[link][session]") {
  BoardScript script;
  script.heartbeat_timeout_ms = 250;
  SimRig rig(script);
  auto session = rig.open(quick_options());
  CHECK(session->config_get(proto::ConfigKey::HeartbeatTimeoutMs) == 250);
  CHECK(session->config_set(proto::ConfigKey::HeartbeatTimeoutMs, 400) == 400);
  CHECK(session->capabilities().heartbeat_timeout_ms == 400);
  CHECK(session->config_get(proto::ConfigKey::HeartbeatTimeoutMs) == 400);
  CHECK_THROWS_WITH(session->config_set(proto::ConfigKey::HeartbeatTimeoutMs, 9),
                    Catch::Contains("bad") && Catch::Contains("= 9") && Catch::Contains("keeps 400"));
  CHECK_THROWS_WITH(session->config_get(proto::ConfigKey::StepRateHz),
                    Catch::Contains(proto::status_name(proto::Status::UnknownKey)));
}
