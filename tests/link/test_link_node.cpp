// The session against the real node core (firmware/core) on a simulated board, so the host and
// the board agree on the wire, the handshake and the watchdog, not just on the fake's reading.
// Host, node and line share one simulated clock (sim_wire.hpp): the watchdog verdicts, the moves'
// durations and the losses fall at exact times, and nothing sleeps.
#include <atomic>
#include <cmath>
#include <random>
#include <catch2/catch.hpp>
#include <chrono>
#include <limits>
#include <deque>

#include "firmware/core/node.hpp"
#include "host/link/session.hpp"
#include "sim_wire.hpp"

namespace {

using namespace std::chrono_literals;
using gaitlab::host::LinkError;
using gaitlab::host::Session;
using gaitlab::host::SessionOptions;
namespace proto = gaitlab::proto;
namespace node = gaitlab::node;
using TimePoint = gaitlab::host::Clock::time_point;

// A board whose UART is a SimWire, whose joints arrive after duration_ms, and whose accelerometer
// reads 1 g up; its microsecond clock is the wire's.
class SimBoardHal final : public node::Hal {
 public:
  explicit SimBoardHal(gaitlab::test::SimWire& wire) : wire_(wire) {}
  size_t serial_read(uint8_t* buf, size_t cap) override {
    size_t n = 0;
    for (; n < cap && !rx_.empty(); ++n) {
      buf[n] = rx_.front();
      rx_.pop_front();
    }
    return n;
  }
  size_t serial_tx_free() override { return std::numeric_limits<size_t>::max(); }  // the wire takes all
  size_t serial_write(const uint8_t* data, size_t len) override {
    wire_.to_host(data, len);
    return len;
  }
  uint32_t micros() override {
    return static_cast<uint32_t>(std::chrono::duration_cast<std::chrono::microseconds>(now().time_since_epoch()).count());
  }
  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override {
    ++moves;
    for (uint8_t i = 0; i < count && i < 8; ++i) positions_[i] = targets[i];
    busy_until_ = now() + std::chrono::milliseconds(duration_ms + slow_move_ms);
  }
  bool joints_busy() override { return now() < busy_until_; }
  void joints_read(int16_t* positions, uint8_t count) override {
    for (uint8_t i = 0; i < count && i < 8; ++i) positions[i] = positions_[i];
  }
  void joints_stop() override { busy_until_ = now(); }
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
  void push(const uint8_t* data, size_t len) { rx_.insert(rx_.end(), data, data + len); }

  int link_timeouts = 0;
  int sessions = 0;
  int moves = 0;
  // Rate-limited joints: a move takes this much longer than the command's duration_ms.
  int slow_move_ms = 0;

 private:
  TimePoint now() const { return wire_.clock().now(); }
  gaitlab::test::SimWire& wire_;
  std::deque<uint8_t> rx_;
  TimePoint busy_until_{};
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

// The node core polled at every simulated millisecond (and whenever bytes reach it), behind a
// simulated line with the faults a test sets (none by default).
struct NodeBench final : gaitlab::test::SimDevice {
  gaitlab::host::SimClock clock;
  std::shared_ptr<gaitlab::test::LinkFaults> faults = std::make_shared<gaitlab::test::LinkFaults>();
  gaitlab::test::SimWire wire{clock, faults};
  SimBoardHal hal{wire};
  std::unique_ptr<node::Node> board = std::make_unique<node::Node>(hal, mega_info());

  NodeBench() { wire.attach(*this); }
  void receive(const uint8_t* data, size_t len, TimePoint) override {
    hal.push(data, len);
    board->poll();
  }
  void tick(TimePoint) override { board->poll(); }
  // A reset: the node comes back in NoSession with its state forgotten, on the same port.
  void restart() { board = std::make_unique<node::Node>(hal, mega_info()); }
  std::unique_ptr<Session> open(const SessionOptions& o) { return Session::open(wire.open(), o); }
  long long ms_since(TimePoint t0) const {
    return std::chrono::duration_cast<std::chrono::milliseconds>(clock.now() - t0).count();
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
  auto session = bench.open(quick_options());
  CHECK(session->capabilities().robot == proto::RobotKind::Mega);
  CHECK(session->capabilities().joint_count == 2);
  CHECK(session->capabilities().fw_minor == 3);
  const gaitlab::host::RobotSample s = session->command(move_to(120, -300, 30));
  CHECK(s.positions == std::vector<int16_t>{120, -300});
  CHECK(s.accel_g[2] == Approx(1.0));
  CHECK_FALSE(s.estopped());
  CHECK(session->stats().last_rtt_ms == Approx(30.0));  // the sample waits for the 30 ms move
}

TEST_CASE("the node's watchdog stays quiet while the host idles for 600 ms", "[link][node]") {
  NodeBench bench;
  auto session = bench.open(quick_options());
  (void)session->command(move_to(10, 10));
  session->idle(600ms);
  CHECK(bench.hal.link_timeouts == 0);
  CHECK(session->alive());
  CHECK(session->command(move_to(20, 20)).positions == std::vector<int16_t>{20, 20});
  CHECK(session->stats().reconnects == 0);
}

TEST_CASE("stop latches the node's e-stop and resume clears it", "[link][node]") {
  NodeBench bench;
  auto session = bench.open(quick_options());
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
  auto session = bench.open(quick_options());
  CHECK(gaitlab::host::command_that_runs(*session, move_to(30, 30)).positions == std::vector<int16_t>{30, 30});
  // The state the last hostd leaves a brat-node in: its exit's ESTOP outlives the connection.
  session->stop();
  CHECK_THROWS_WITH(gaitlab::host::command_that_runs(*session, move_to(90, 90)), Catch::Contains("e-stopped"));
  session->resume();
  CHECK(gaitlab::host::command_that_runs(*session, move_to(90, 90)).positions == std::vector<int16_t>{90, 90});
}

TEST_CASE("config round-trips through the real node and a bad value is refused", "[link][node]") {
  NodeBench bench;
  auto session = bench.open(quick_options());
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
  auto session = bench.open(quick_options());
  (void)session->command(move_to(30, 30));
  // A restart shows as an uptime below the last one once the node has been up a while.
  session->idle(200ms);
  bench.restart();
  const gaitlab::host::RobotSample s = session->command(move_to(60, -60));
  CHECK(s.positions == std::vector<int16_t>{60, -60});
  INFO("reconnect reason: " << session->stats().last_reconnect_reason << "; restarts seen "
                             << session->stats().board_restarts << ", copies re-sent " << session->stats().retransmits);
  CHECK(session->stats().reconnects == 1);
  CHECK(bench.hal.sessions == 2);
  CHECK_THAT(session->stats().last_reconnect_reason, Catch::Contains("the board restarted"));
}

TEST_CASE("a 300 ms one-way delay gives a session whose CLEAR_ESTOP and commands succeed", "[link][node][latency]") {
  NodeBench bench;
  bench.faults->set_delay(300ms);
  auto session = bench.open(SessionOptions{});  // the defaults hostd runs with
  session->resume();
  for (int i = 1; i <= 3; ++i)
    CHECK(session->command(move_to(int16_t(10 * i), 0)).positions == std::vector<int16_t>{int16_t(10 * i), 0});
  CHECK(bench.hal.link_timeouts == 0);
  CHECK(session->stats().reconnects == 0);
  CHECK(session->stats().rtt_ms == Approx(600.0));
}

TEST_CASE("a delay that starts mid-run is recovered and named as the board's watchdog, not a restart",
          "[link][node][latency]") {
  NodeBench bench;
  auto session = bench.open(SessionOptions{});
  CHECK(session->command(move_to(5, 5)).positions == std::vector<int16_t>{5, 5});
  bench.faults->set_delay(300ms);  // longer than the node's 250 ms watchdog: it fires once
  CHECK(session->command(move_to(6, 6)).positions == std::vector<int16_t>{6, 6});
  CHECK(session->command(move_to(7, 7)).positions == std::vector<int16_t>{7, 7});
  CHECK(bench.hal.link_timeouts == 1);
  CHECK(session->stats().reconnects == 1);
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
  session->idle(1s);
  CHECK(bench.faults->dropped_to_board == 34);
  CHECK(bench.hal.link_timeouts == 0);
  CHECK(session->alive());
}

TEST_CASE("a copy that comes during a slow move is answered busy and the move's sample is taken",
          "[link][node][retransmit]") {
  NodeBench bench;
  auto session = bench.open(eager_options());
  bench.hal.slow_move_ms = 300;  // longer than the first waits: copies go out during the move
  CHECK(session->command(move_to(70, 80)).positions == std::vector<int16_t>{70, 80});
  // Copies at 50, 100, 150 and 200 ms (four flat 50 ms waits), then a 100 ms wait the sample ends.
  CHECK(session->stats().retransmits == 4);
  CHECK(session->stats().reconnects == 0);
  CHECK(bench.hal.moves == 1);
}

TEST_CASE("a relative move whose sample is lost runs once on the real node", "[link][node][retransmit]") {
  NodeBench bench;
  auto session = bench.open(quick_options());
  bench.faults->drop_to_host(gaitlab::test::lose_first(proto::MsgType::SensorSample, 1));
  const proto::JointCommand nudge = move_by(10, -10);
  CHECK(session->command(nudge).positions == std::vector<int16_t>{10, -10});
  CHECK(bench.faults->dropped_to_host == 1);
  CHECK(session->stats().retransmits == 1);
  CHECK(bench.hal.moves == 1);
  // A new command is not a copy: it moves.
  CHECK(session->command(nudge).positions == std::vector<int16_t>{20, -20});
  CHECK(bench.hal.moves == 2);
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
  CHECK(bench.hal.moves == 100);
  CHECK(bench.faults->dropped_to_board + bench.faults->dropped_to_host >= 20);
  CHECK(session->stats().retransmits >= 10);
}
