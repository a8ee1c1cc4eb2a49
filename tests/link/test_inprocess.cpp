// hostd's in-process emulator on the session's own clock: host timers, the node's clock and the
// physics are one simulated time that moves only while the session waits.
#include <catch2/catch.hpp>
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "host/app/inprocess_transport.hpp"
#include "host/link/session.hpp"
#include "sim/emu/emulator.hpp"

namespace {

using namespace std::chrono_literals;
using gaitlab::host::EmulatorAccess;
using gaitlab::host::Session;
namespace proto = gaitlab::proto;

struct InProcess {
  // Before the session: its destructor's ESTOP still reaches the event sink, which writes here.
  std::vector<std::string> events;
  EmulatorAccess* access = nullptr;
  std::unique_ptr<Session> session;
  InProcess(const std::string& robot, uint64_t seed) {
    session = Session::open(gaitlab::host::make_inprocess_transport(robot, seed, &access));
    access->with([&](gaitlab::sim::Emulator& e) {
      e.set_event_sink([this](const nlohmann::json& ev) { events.push_back(ev["event"]); });
    });
  }
  uint64_t emulator_us() {
    uint64_t us = 0;
    access->with([&](gaitlab::sim::Emulator& e) { us = e.now_us(); });
    return us;
  }
  uint64_t physics_steps() {
    uint64_t n = 0;
    access->with([&](gaitlab::sim::Emulator& e) { n = e.physics_steps(); });
    return n;
  }
  uint64_t session_us() const {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(session->clock().now().time_since_epoch()).count());
  }
};

proto::JointCommand mega_nudge(int joint, int16_t steps) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.count = gaitlab::sim::MegaModel::kJoints;
  cmd.targets[joint] = steps;
  return cmd;
}

proto::JointCommand brat_pose(int16_t pulse_us, uint16_t duration_ms) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.count = 6;
  cmd.duration_ms = duration_ms;
  for (int j = 0; j < 6; ++j) cmd.targets[j] = pulse_us;
  return cmd;
}

}  // namespace

TEST_CASE("the in-process session waits on the emulator's clock, which stands still between calls",
          "[link][inprocess]") {
  InProcess mega("mega", 1);
  CHECK(mega.session->clock().lockstep());
  CHECK(mega.session_us() == mega.emulator_us());
  const uint64_t before = mega.session_us();
  const uint64_t steps_before = mega.physics_steps();
  // The host computing between two calls (reading the emulator, say): no time passes.
  CHECK(mega.emulator_us() == before);
  CHECK(mega.physics_steps() == steps_before);
  (void)mega.session->command(mega_nudge(0, 10));
  CHECK(mega.session_us() == mega.emulator_us());
  CHECK(mega.session_us() > before);
}

TEST_CASE("physics and the node clock run while the host idles, in step with the host's timers",
          "[link][inprocess]") {
  InProcess mega("mega", 1);
  const uint64_t t0 = mega.emulator_us();
  const uint64_t steps0 = mega.physics_steps();
  const uint64_t beats0 = mega.session->stats().heartbeats_tx;
  mega.session->idle(500ms);
  CHECK(mega.emulator_us() - t0 == 500000);
  CHECK(mega.physics_steps() - steps0 == 500);  // the Mega's 1 ms physics step
  CHECK(mega.session->stats().heartbeats_tx - beats0 == 20);  // every 25 ms
  CHECK(mega.session->stats().heartbeats_rx >= 5);            // the node's, every 100 ms
  CHECK(mega.session->alive());
}

TEST_CASE("a command longer than the node's watchdog completes on the host's own heartbeats",
          "[link][inprocess]") {
  InProcess brat("brat", 1);
  const uint64_t t0 = brat.emulator_us();
  const uint64_t beats0 = brat.session->stats().heartbeats_tx;
  const gaitlab::host::RobotSample s = brat.session->command(brat_pose(1600, 1000));
  CHECK(s.positions.size() == 6);
  CHECK(brat.emulator_us() - t0 == 1000000);  // the sample at the move's end, to the microsecond
  // The host beat through the move, every 25 ms (nothing is injected on its behalf), so the
  // node's 250 ms watchdog never fired.
  CHECK(brat.session->stats().heartbeats_tx - beats0 == 40);
  CHECK(std::count(brat.events.begin(), brat.events.end(), "link_timeout") == 0);
  CHECK(brat.session->stats().reconnects == 0);
}

TEST_CASE("the same seed and commands give the same samples at the same simulated times", "[link][inprocess]") {
  struct Run {
    std::vector<std::vector<int16_t>> positions;
    std::vector<double> accel_z;
    std::vector<uint64_t> times_us;
  };
  const auto run = [](uint64_t seed) {
    InProcess mega("mega", seed);
    Run r;
    for (int i = 0; i < 30; ++i) {
      const gaitlab::host::RobotSample s = mega.session->command(mega_nudge(i % 6, i % 3 == 0 ? -10 : 10));
      r.positions.push_back(s.positions);
      r.accel_z.push_back(s.accel_g[2]);
      r.times_us.push_back(mega.session_us());
    }
    return r;
  };
  const Run a = run(3);
  const Run b = run(3);
  CHECK(a.positions == b.positions);
  CHECK(a.accel_z == b.accel_z);
  CHECK(a.times_us == b.times_us);
  CHECK(run(4).accel_z != a.accel_z);
}
