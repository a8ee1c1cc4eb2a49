// The session against the real node core (firmware/core) running behind a pty, so the host and
// the board agree on the wire, the handshake and the watchdog, not just on the fake's reading.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <random>
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "faulty_transport.hpp"
#include "firmware/core/node.hpp"
#include "host/link/session.hpp"
#include "raw_pty.hpp"

namespace {

using namespace std::chrono_literals;
using gaitlab::host::LinkError;
using gaitlab::host::Session;
using gaitlab::host::SessionOptions;
namespace proto = gaitlab::proto;
namespace node = gaitlab::node;
using Clock = std::chrono::steady_clock;

// A board whose UART is a pty master, whose joints arrive after duration_ms, and whose
// accelerometer reads 1 g up.
class PtyHal final : public node::Hal {
 public:
  explicit PtyHal(int fd) : fd_(fd), start_(Clock::now()) {}
  size_t serial_read(uint8_t* buf, size_t cap) override {
    const ssize_t n = ::read(fd_, buf, cap);
    return n > 0 ? static_cast<size_t>(n) : 0;
  }
  size_t serial_write(const uint8_t* data, size_t len) override {
    const ssize_t n = ::write(fd_, data, len);
    return n > 0 ? static_cast<size_t>(n) : 0;
  }
  uint32_t micros() override {
    return static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - start_).count());
  }
  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override {
    ++moves;
    for (uint8_t i = 0; i < count && i < 8; ++i) positions_[i] = targets[i];
    busy_until_ = Clock::now() + std::chrono::milliseconds(duration_ms + slow_move_ms);
  }
  bool joints_busy() override { return Clock::now() < busy_until_; }
  void joints_read(int16_t* positions, uint8_t count) override {
    for (uint8_t i = 0; i < count && i < 8; ++i) positions[i] = positions_[i];
  }
  void joints_stop() override { busy_until_ = Clock::now(); }
  bool accel_read(int16_t raw[3]) override {
    raw[0] = 0;
    raw[1] = 0;
    raw[2] = 256;
    return true;
  }
  void on_event(node::Event event, uint16_t) override {
    if (event == node::Event::LinkTimeout) ++link_timeouts;
    if (event == node::Event::SessionStarted) ++sessions;
  }
  std::atomic<int> link_timeouts{0};
  std::atomic<int> sessions{0};
  std::atomic<int> moves{0};
  // Rate-limited joints: a move takes this much longer than the command's duration_ms.
  std::atomic<int> slow_move_ms{0};

 private:
  int fd_;
  Clock::time_point start_;
  Clock::time_point busy_until_{};
  int16_t positions_[8] = {};
};

node::BoardInfo mega_info() {
  node::BoardInfo info{};
  info.robot = proto::RobotKind::Mega;
  info.fw_major = 0;
  info.fw_minor = 3;
  info.sensor = proto::SensorKind::Adxl345;
  info.accel_lsb_per_g = 256;
  info.up_axis = 2;
  info.up_sign = 1;
  info.joint_count = 2;
  for (uint8_t j = 0; j < 2; ++j) info.joints[j] = {proto::JointKind::StepperSteps, -2048, 2048};
  return info;
}

// The node's main loop on a thread, over the master side of a raw pty; the session reaches it
// through a faulty transport (no faults unless a test sets them).
struct NodeBench {
  gaitlab::test::RawPty pty;
  const int& master = pty.master;
  const std::string& name = pty.name;
  std::unique_ptr<PtyHal> hal;
  std::unique_ptr<node::Node> board;
  std::atomic<bool> stop{false};
  std::thread loop;
  std::shared_ptr<gaitlab::test::LinkFaults> faults = std::make_shared<gaitlab::test::LinkFaults>();

  NodeBench() {
    REQUIRE(::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK) == 0);
    hal = std::make_unique<PtyHal>(master);
    start();
  }
  ~NodeBench() { halt(); }
  void start() {
    board = std::make_unique<node::Node>(*hal, mega_info());
    stop = false;
    loop = std::thread([this] {
      while (!stop) {
        board->poll();
        pollfd p{master, POLLIN, 0};
        (void)::poll(&p, 1, 1);
      }
    });
  }
  void halt() {
    stop = true;
    loop.join();
  }
  // A reset: the node comes back in NoSession with its state forgotten, on the same port.
  void restart() {
    halt();
    start();
  }
  std::unique_ptr<Session> open(const SessionOptions& o) {
    return Session::open(gaitlab::test::make_faulty_transport(gaitlab::host::open_transport(name), faults), o);
  }
};

SessionOptions quick_options() {
  SessionOptions o;
  o.first_heartbeat_wait = 500ms;
  o.hello_timeout = 200ms;
  o.command_timeout = 500ms;
  return o;
}

proto::JointCommand move_to(int16_t a, int16_t b, uint16_t duration_ms = 0) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteSteps;
  cmd.duration_ms = duration_ms;
  cmd.count = 2;
  cmd.targets[0] = a;
  cmd.targets[1] = b;
  return cmd;
}

// Copies go out 50 ms after the first: a lost frame costs little, a slow move gets copies.
SessionOptions eager_options() {
  SessionOptions o = quick_options();
  o.retransmit_timeout = 50ms;
  return o;
}

proto::JointCommand move_by(int16_t a, int16_t b) {
  proto::JointCommand cmd = move_to(a, b);
  cmd.mode = proto::CommandMode::RelativeSteps;
  return cmd;
}

}  // namespace

TEST_CASE("the real node core handshakes and answers a command with its sample", "[link][node]") {
  NodeBench bench;
  auto session = Session::open(gaitlab::host::open_transport(bench.name), quick_options());
  CHECK(session->capabilities().robot == proto::RobotKind::Mega);
  CHECK(session->capabilities().joint_count == 2);
  CHECK(session->capabilities().fw_minor == 3);
  const gaitlab::host::RobotSample s = session->command(move_to(120, -300, 30));
  CHECK(s.positions == std::vector<int16_t>{120, -300});
  CHECK(s.accel_g[2] == Approx(1.0));
  CHECK_FALSE(s.estopped());
  CHECK(session->stats().last_rtt_ms >= 25.0);  // the sample waits for the 30 ms move
}

TEST_CASE("the node's watchdog stays quiet while the host idles for 600 ms", "[link][node]") {
  NodeBench bench;
  auto session = Session::open(gaitlab::host::open_transport(bench.name), quick_options());
  (void)session->command(move_to(10, 10));
  std::this_thread::sleep_for(600ms);  // the idle caller under test, not a synchronisation
  CHECK(bench.hal->link_timeouts == 0);
  CHECK(session->alive());
  CHECK(session->command(move_to(20, 20)).positions == std::vector<int16_t>{20, 20});
  CHECK(session->stats().reconnects == 0);
}

TEST_CASE("stop latches the node's e-stop and resume clears it", "[link][node]") {
  NodeBench bench;
  auto session = Session::open(gaitlab::host::open_transport(bench.name), quick_options());
  (void)session->command(move_to(50, 50));
  session->stop();
  const gaitlab::host::RobotSample stopped = session->command(move_to(400, 400));
  CHECK(stopped.estopped());
  CHECK(stopped.positions == std::vector<int16_t>{50, 50});
  session->resume();
  const gaitlab::host::RobotSample moved = session->command(move_to(400, 400));
  CHECK_FALSE(moved.estopped());
  CHECK(moved.positions == std::vector<int16_t>{400, 400});
}

TEST_CASE("a task's command on an e-stopped node is an error naming the stop, not a sample", "[link][node]") {
  NodeBench bench;
  auto session = Session::open(gaitlab::host::open_transport(bench.name), quick_options());
  CHECK(gaitlab::host::command_that_runs(*session, move_to(30, 30)).positions == std::vector<int16_t>{30, 30});
  // The state the last hostd leaves a brat-node in: its exit's ESTOP outlives the connection.
  session->stop();
  CHECK_THROWS_WITH(gaitlab::host::command_that_runs(*session, move_to(90, 90)), Catch::Contains("e-stopped"));
  session->resume();
  CHECK(gaitlab::host::command_that_runs(*session, move_to(90, 90)).positions == std::vector<int16_t>{90, 90});
}

TEST_CASE("config round-trips through the real node and a bad value is refused", "[link][node]") {
  NodeBench bench;
  auto session = Session::open(gaitlab::host::open_transport(bench.name), quick_options());
  const int32_t before = session->config_get(proto::ConfigKey::HeartbeatTimeoutMs);
  CHECK(before == session->capabilities().heartbeat_timeout_ms);
  CHECK(session->config_set(proto::ConfigKey::HeartbeatTimeoutMs, before + 50) == before + 50);
  CHECK(session->config_get(proto::ConfigKey::HeartbeatTimeoutMs) == before + 50);
  CHECK_THROWS_AS(session->config_set(proto::ConfigKey::HeartbeatTimeoutMs, 1), LinkError);
  CHECK(session->config_get(proto::ConfigKey::HeartbeatTimeoutMs) == before + 50);
}

TEST_CASE("a node that restarts mid-session gets a new handshake and the command succeeds",
          "[link][node]") {
  NodeBench bench;
  auto session = Session::open(gaitlab::host::open_transport(bench.name), quick_options());
  (void)session->command(move_to(30, 30));
  // A restart shows as an uptime below the last one once the node has been up a while.
  const auto deadline = Clock::now() + 2s;
  while (session->last_heartbeat()->uptime_ms < 150 && Clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  bench.restart();
  const gaitlab::host::RobotSample s = session->command(move_to(60, -60));
  CHECK(s.positions == std::vector<int16_t>{60, -60});
  INFO("reconnect reason: " << session->stats().last_reconnect_reason << "; restarts seen "
                             << session->stats().board_restarts << ", copies re-sent " << session->stats().retransmits);
  CHECK(session->stats().reconnects == 1);
  CHECK(bench.hal->sessions == 2);
  CHECK_THAT(session->stats().last_reconnect_reason, Catch::Contains("the board restarted"));
}

TEST_CASE("a 300 ms one-way delay gives a session whose CLEAR_ESTOP and commands succeed", "[link][node][latency]") {
  NodeBench bench;
  bench.faults->set_delay(300ms);
  auto session = bench.open(SessionOptions{});  // the defaults hostd runs with
  session->resume();
  for (int i = 1; i <= 3; ++i)
    CHECK(session->command(move_to(int16_t(10 * i), 0)).positions == std::vector<int16_t>{int16_t(10 * i), 0});
  CHECK(bench.hal->link_timeouts == 0);
  CHECK(session->stats().reconnects == 0);
  CHECK(session->stats().rtt_ms >= 550.0);
}

TEST_CASE("a delay that starts mid-run is recovered and named as the board's watchdog, not a restart",
          "[link][node][latency]") {
  NodeBench bench;
  auto session = bench.open(SessionOptions{});
  CHECK(session->command(move_to(5, 5)).positions == std::vector<int16_t>{5, 5});
  bench.faults->set_delay(300ms);  // longer than the node's 250 ms watchdog: it fires once
  CHECK(session->command(move_to(6, 6)).positions == std::vector<int16_t>{6, 6});
  CHECK(session->command(move_to(7, 7)).positions == std::vector<int16_t>{7, 7});
  CHECK(bench.hal->link_timeouts >= 1);
  CHECK(session->stats().reconnects >= 1);
  const std::string why = session->stats().last_reconnect_reason;
  CHECK_THAT(why, Catch::Contains("watchdog"));
  CHECK_THAT(why, !Catch::Contains("restarted"));
  CHECK(session->stats().board_restarts == 0);
}

TEST_CASE("five host heartbeats lost in a row do not trip the node's 250 ms watchdog", "[link][node]") {
  NodeBench bench;
  auto session = bench.open(quick_options());
  (void)session->command(move_to(1, 1));
  int n = 0;
  bench.faults->drop_to_board([&](const proto::Frame& f) {
    return f.header.type == proto::MsgType::Heartbeat && (n++ % 6) != 5;  // 5 lost, 1 through
  });
  std::this_thread::sleep_for(1s);  // the idle caller under test, not a synchronisation
  CHECK(bench.faults->dropped_to_board >= 20);
  CHECK(bench.hal->link_timeouts == 0);
  CHECK(session->alive());
}

TEST_CASE("a copy that comes during a slow move is answered busy and the move's sample is taken",
          "[link][node][retransmit]") {
  NodeBench bench;
  auto session = bench.open(eager_options());
  bench.hal->slow_move_ms = 300;  // longer than the first waits: copies go out during the move
  CHECK(session->command(move_to(70, 80)).positions == std::vector<int16_t>{70, 80});
  CHECK(session->stats().retransmits >= 1);
  CHECK(session->stats().reconnects == 0);
  CHECK(bench.hal->moves == 1);
}

TEST_CASE("a relative move whose sample is lost runs once on the real node", "[link][node][retransmit]") {
  NodeBench bench;
  auto session = bench.open(quick_options());
  bench.faults->drop_to_host(gaitlab::test::lose_first(proto::MsgType::SensorSample, 1));
  const proto::JointCommand nudge = move_by(10, -10);
  CHECK(session->command(nudge).positions == std::vector<int16_t>{10, -10});
  CHECK(bench.faults->dropped_to_host == 1);
  CHECK(session->stats().retransmits >= 1);
  CHECK(bench.hal->moves == 1);
  // A new command is not a copy: it moves.
  CHECK(session->command(nudge).positions == std::vector<int16_t>{20, -20});
  CHECK(bench.hal->moves == 2);
}

TEST_CASE("100 relative moves over a link losing 1 % of its bytes each way all run exactly once",
          "[link][node][retransmit]") {
  NodeBench bench;
  auto session = bench.open(eager_options());
  // A frame is lost when any of its bytes is: 1 - 0.99^(wire length), about 1 in 5 here. Seeded,
  // so the losses are the same each run even if which frame meets which draw is not.
  std::mt19937 rng(20261215u);
  const auto lossy = [&](const proto::Frame& f) {
    const double wire_len = f.header.len + proto::kHeaderSize + proto::kCrcSize + 2;
    return std::uniform_real_distribution<double>(0.0, 1.0)(rng) < 1.0 - std::pow(0.99, wire_len);
  };
  bench.faults->drop_to_board(lossy);
  bench.faults->drop_to_host(lossy);
  const proto::JointCommand nudge = move_by(1, -1);
  std::vector<int16_t> last;
  for (int i = 0; i < 100; ++i) last = session->command(nudge).positions;
  CHECK(last == std::vector<int16_t>{100, -100});
  CHECK(bench.hal->moves == 100);
  CHECK(bench.faults->dropped_to_board + bench.faults->dropped_to_host >= 20);
  CHECK(session->stats().retransmits >= 10);
}
