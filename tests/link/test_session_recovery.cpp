// The session on a lossy or slow link, against the scripted fake board: what is re-sent, how, and
// what a failure says. Losses are picked frames (sim_wire.hpp), not random ones, and time is
// simulated (sim_rig.hpp): every wait and count below is exact.
#include <catch2/catch.hpp>
#include <atomic>
#include <chrono>
#include <functional>

#include "host/link/session.hpp"
#include "sim_rig.hpp"

namespace {

using namespace std::chrono_literals;
using gaitlab::host::LinkError;
using gaitlab::host::Session;
using gaitlab::host::SessionOptions;
using gaitlab::test::BoardScript;
using gaitlab::test::FakeBoard;
using gaitlab::test::SimRig;
using gaitlab::test::idle_until;
using gaitlab::test::lose_first;
namespace proto = gaitlab::proto;

SessionOptions quick_options() {
  SessionOptions o;
  o.first_heartbeat_wait = 1000ms;
  o.hello_timeout = 500ms;
  o.retransmit_timeout = 150ms;
  o.command_timeout = 1000ms;
  return o;
}

bool flagged(const FakeBoard::CommandSeen& c) { return c.flags & proto::kFlagRetransmit; }

// The scripted board on a simulated line whose faults the test picks.
struct Rig : SimRig {
  using SimRig::SimRig;
  std::unique_ptr<Session> open(const SessionOptions& o = quick_options()) { return SimRig::open(o); }
};

proto::JointCommand nudge(int16_t steps) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.count = 2;
  cmd.targets[0] = steps;
  cmd.targets[1] = static_cast<int16_t>(-steps);
  return cmd;
}

}  // namespace

TEST_CASE("a lost JOINT_COMMAND is re-sent with its seq and the retransmit flag", "[link][retransmit]") {
  Rig rig;
  auto session = rig.open();
  rig.faults->drop_to_board(lose_first(proto::MsgType::JointCommand, 1));
  const gaitlab::host::RobotSample s = session->command(nudge(10));
  CHECK(s.positions == std::vector<int16_t>{10, -10});
  const auto seen = rig.board.commands_seen();
  REQUIRE(!seen.empty());
  for (const auto& c : seen) CHECK(flagged(c));  // the first copy never arrived
  for (const auto& c : seen) CHECK(c.seq == seen[0].seq);
  CHECK(rig.faults->dropped_to_board == 1);
  CHECK(session->stats().retransmits == 1);
  CHECK(session->stats().timeouts == 1);
  CHECK(session->stats().reconnects == 0);
  CHECK(rig.board.moves == 1);
}

TEST_CASE("a lost SENSOR_SAMPLE is answered again by a copy and the relative move runs once", "[link][retransmit]") {
  Rig rig;
  auto session = rig.open();
  rig.faults->drop_to_host(lose_first(proto::MsgType::SensorSample, 1));
  const gaitlab::host::RobotSample s = session->command(nudge(25));
  CHECK(s.positions == std::vector<int16_t>{25, -25});
  const auto seen = rig.board.commands_seen();
  REQUIRE(seen.size() == 2);
  CHECK_FALSE(flagged(seen[0]));
  for (size_t i = 1; i < seen.size(); ++i) CHECK((flagged(seen[i]) && seen[i].seq == seen[0].seq));
  CHECK(rig.board.moves == 1);
  CHECK(rig.board.duplicates_answered == 1);
  // The next command is a new one: a new seq, no flag, and it moves.
  CHECK(session->command(nudge(5)).positions == std::vector<int16_t>{30, -30});
  CHECK(rig.board.moves == 2);
}

TEST_CASE("a new command never reuses the previous command's seq, so its lost first copy still moves",
          "[link][retransmit]") {
  Rig rig;
  auto session = rig.open();
  REQUIRE(session->command(nudge(10)).positions == std::vector<int16_t>{10, -10});
  const uint8_t first_seq = rig.board.commands_seen().back().seq;
  // Watch every frame to the board; once the heartbeats have brought the host's frame counter
  // round to the seq before first_seq, the next command's first copy is lost.
  auto last_seq = std::make_shared<std::atomic<int>>(-1);
  auto lose_next_command = std::make_shared<std::atomic<bool>>(false);
  rig.faults->drop_to_board([=](const proto::Frame& f) {
    last_seq->store(f.header.seq);
    if (f.header.type != proto::MsgType::JointCommand || !lose_next_command->load()) return false;
    lose_next_command->store(false);
    return true;
  });
  const int just_before = (first_seq + 255) % 256;
  REQUIRE(idle_until(*session, [&] { return last_seq->load() == just_before; }, 20s));
  lose_next_command->store(true);
  CHECK(session->command(nudge(5)).positions == std::vector<int16_t>{15, -15});
  CHECK(rig.board.moves == 2);
  CHECK(rig.board.commands_seen().back().seq != first_seq);
}

TEST_CASE("five lost copies of a command in a row cost no reconnect", "[link][retransmit]") {
  Rig rig;
  auto session = rig.open();
  rig.faults->drop_to_board(lose_first(proto::MsgType::JointCommand, 5));
  CHECK(session->command(nudge(1)).positions == std::vector<int16_t>{1, -1});
  CHECK(session->stats().retransmits == 5);
  CHECK(session->stats().reconnects == 0);
  CHECK(rig.board.hellos == 1);
}

TEST_CASE("answers to re-sent commands do not feed the round-trip estimate", "[link][retransmit]") {
  Rig rig;
  auto session = rig.open();
  // Every command's first copy is lost: each answer could belong to either copy (Karn).
  rig.faults->drop_to_board([](const proto::Frame& f) {
    return f.header.type == proto::MsgType::JointCommand && !(f.header.flags & proto::kFlagRetransmit);
  });
  const auto t0 = rig.clock.now();
  for (int i = 0; i < 20; ++i) CHECK(session->command(nudge(1)).positions.size() == 2);
  // 150 ms each (the floor, then Karn's backed-off start); waits that fed on themselves took 18 s
  // (doubling to the 1 s cap).
  CHECK(rig.ms_since(t0) == 20 * 150);
  CHECK(session->stats().retransmits == 20);
  // The HELLO's clean round trip (an instant here), not the 150 ms waits each answer came after.
  CHECK(session->stats().rtt_ms == 0.0);
  CHECK(session->stats().reconnects == 0);
}

TEST_CASE("after the copies run out the session re-handshakes and re-sends the same seq flagged",
          "[link][retransmit]") {
  Rig rig;
  SessionOptions o = quick_options();
  o.retransmits = 1;
  auto session = rig.open(o);
  // Every command is lost until the board has seen a second HELLO.
  rig.faults->drop_to_board([&](const proto::Frame& f) {
    return f.header.type == proto::MsgType::JointCommand && rig.board.hellos < 2;
  });
  CHECK(session->command(nudge(7)).positions == std::vector<int16_t>{7, -7});
  CHECK(session->stats().reconnects == 1);
  CHECK_THAT(session->stats().last_reconnect_reason, Catch::Contains("no answer to JOINT_COMMAND"));
  const auto seen = rig.board.commands_seen();
  REQUIRE(!seen.empty());
  for (const auto& c : seen) CHECK((c.hellos_before == 2 && flagged(c)));
  CHECK(rig.faults->dropped_to_board == 2);
}

TEST_CASE("a command that no copy gets through to is a LinkError counting the copies", "[link][retransmit]") {
  Rig rig;
  SessionOptions o = quick_options();
  o.retransmits = 2;
  o.reconnect = false;
  auto session = rig.open(o);
  rig.faults->drop_to_board([](const proto::Frame& f) { return f.header.type == proto::MsgType::JointCommand; });
  CHECK_THROWS_WITH(session->command(nudge(1)), Catch::Contains("no answer to JOINT_COMMAND seq") &&
                                                    Catch::Contains("in 3 copies"));
  CHECK(session->stats().timeouts == 3);
}

TEST_CASE("CLEAR_ESTOP and CONFIG_SET are re-sent when their answers are lost", "[link][retransmit]") {
  Rig rig;
  auto session = rig.open();
  rig.faults->drop_to_host(lose_first(proto::MsgType::Ack, 1));
  session->resume();
  CHECK(rig.board.clear_estops == 2);
  rig.faults->drop_to_host(lose_first(proto::MsgType::ConfigValue, 1));
  CHECK(session->config_set(proto::ConfigKey::HeartbeatTimeoutMs, 200) == 200);
  rig.faults->drop_to_board(lose_first(proto::MsgType::ConfigGet, 1));
  CHECK(session->config_get(proto::ConfigKey::HeartbeatTimeoutMs) == 200);
  CHECK(session->stats().retransmits == 3);
  CHECK(session->stats().reconnects == 0);
}

TEST_CASE("a CONFIG_SET answered by an ACK is a LinkError naming the ACK", "[link][session]") {
  BoardScript script;
  script.config_set = gaitlab::test::ConfigSetReply::Ack;
  Rig rig(script);
  auto session = rig.open();
  CHECK_THROWS_WITH(session->config_set(proto::ConfigKey::HeartbeatTimeoutMs, 200),
                    Catch::Contains("answered CONFIG_SET key 1 with an ACK (status ok)") &&
                        Catch::Contains("not a CONFIG_VALUE"));
  CHECK(session->stats().retransmits == 0);  // an answer, if a wrong one: not re-sent
  CHECK(session->config_get(proto::ConfigKey::HeartbeatTimeoutMs) == 250);
}

TEST_CASE("a HELLO answered by an ACK is a LinkError, not a crash", "[link][session]") {
  BoardScript script;
  script.hello = gaitlab::test::HelloReply::Ack;
  Rig rig(script);
  CHECK_THROWS_WITH(rig.open(), Catch::Contains("answered HELLO with an ACK"));
}

TEST_CASE("a round trip longer than the HELLO timeout still opens the session, heartbeats flowing",
          "[link][latency]") {
  Rig rig;
  rig.faults->set_delay(350ms);
  SessionOptions o;  // the defaults: 500 ms per HELLO, shorter than the 700 ms round trip
  auto session = rig.open(o);
  CHECK(session->stats().rtt_ms == Approx(700.0));
  // The second HELLO went out before the first's CAPABILITIES came; it reaches the board later.
  CHECK(idle_until(*session, [&] { return rig.board.hellos >= 2; }, 2s));
  session->resume();
  CHECK(session->command(nudge(3)).positions == std::vector<int16_t>{3, -3});
  // The board's session began when the first HELLO arrived, a round trip before the host knew.
  CHECK(rig.board.longest_host_gap_ms <= 25);  // never longer than one heartbeat period
  CHECK(session->stats().reconnects == 0);
  CHECK(session->stats().retransmits == 0);  // waits follow the measured round trip
}

TEST_CASE("a board watchdog and a board restart are told apart and both re-handshake", "[link][session]") {
  Rig rig;
  auto session = rig.open();
  CHECK(session->command(nudge(1)).positions.size() == 2);

  rig.board.send_fault(proto::FaultCode::LinkTimeout);
  rig.board.end_session(false);
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 2s));
  CHECK(session->command(nudge(1)).positions.size() == 2);
  std::string why = session->stats().last_reconnect_reason;
  CHECK_THAT(why, Catch::Contains("watchdog"));
  CHECK_THAT(why, !Catch::Contains("restarted"));
  CHECK(session->stats().board_link_timeouts == 1);

  // An uptime that restarted from 0 is below the last one only once the board has been up a while.
  REQUIRE(idle_until(*session, [&] { return session->last_heartbeat()->uptime_ms >= 150; }, 2s));
  rig.board.end_session(true);
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 2s));
  CHECK(session->command(nudge(1)).positions.size() == 2);
  why = session->stats().last_reconnect_reason;
  CHECK_THAT(why, Catch::Contains("the board restarted (its uptime went from"));
  CHECK(session->stats().board_restarts == 1);
  CHECK(session->stats().reconnects == 2);
}

TEST_CASE("duplicated heartbeats and samples neither end the session nor answer the next command",
          "[link][session]") {
  Rig rig;
  auto session = rig.open();
  rig.faults->duplicate_to_host([](const proto::Frame& f) {
    return f.header.type == proto::MsgType::Heartbeat || f.header.type == proto::MsgType::SensorSample;
  });
  for (int i = 1; i <= 5; ++i) {
    const gaitlab::host::RobotSample s = session->command(nudge(1));
    CHECK(s.positions == std::vector<int16_t>{int16_t(i), int16_t(-i)});
  }
  REQUIRE(idle_until(*session, [&] { return session->stats().heartbeats_rx >= 6; }, 2s));
  CHECK(session->alive());
  CHECK(session->stats().board_restarts == 0);
  CHECK(session->stats().reconnects == 0);
}

TEST_CASE("a CLEAR_ESTOP refused with no_session re-handshakes and is sent again", "[link][session]") {
  Rig rig;
  auto session = rig.open();
  rig.board.mute_heartbeats = true;  // only the NACK can tell
  rig.board.end_session(false);
  session->resume();
  CHECK(rig.board.clear_estops == 2);
  CHECK(session->stats().reconnects == 1);
  CHECK_THAT(session->stats().last_reconnect_reason,
             Catch::Contains("answered CLEAR_ESTOP seq") && Catch::Contains("no restart seen"));
}

TEST_CASE("a board with a shared secret takes a HELLO whose auth answers its challenge", "[link][auth]") {
  BoardScript script;
  script.secret = "correct horse";
  Rig rig(script);
  SessionOptions o = quick_options();
  o.secret = "correct horse";
  auto session = rig.open(o);
  CHECK(session->command(nudge(2)).positions.size() == 2);
  // A second handshake answers the new challenge.
  rig.board.end_session(false);
  REQUIRE(idle_until(*session, [&] { return !session->alive(); }, 2s));
  CHECK(session->command(nudge(2)).positions.size() == 2);
  CHECK(rig.board.refused_hellos == 0);
  CHECK(rig.board.hellos == 2);
}

TEST_CASE("a refusal of a HELLO that answered a spent challenge is not final", "[link][auth]") {
  BoardScript script;
  script.secret = "correct horse";
  Rig rig(script);
  // The board takes the first HELLO and moves to a new challenge, but its CAPABILITIES is lost;
  // the second HELLO left before the new challenge arrived and is refused.
  rig.faults->set_delay(300ms);
  rig.faults->drop_to_host(lose_first(proto::MsgType::Capabilities, 1));
  SessionOptions o;
  o.secret = "correct horse";
  o.hello_attempts = 4;  // two of them answered too late or refused on a 600 ms round trip
  auto session = rig.open(o);
  CHECK(rig.board.refused_hellos == 1);
  CHECK(session->command(nudge(4)).positions == std::vector<int16_t>{4, -4});
}

TEST_CASE("a wrong or missing secret is a LinkError naming --secret-file, not retried", "[link][auth]") {
  BoardScript script;
  script.secret = "correct horse";
  Rig rig(script);
  SessionOptions o = quick_options();
  o.secret = "battery staple";
  CHECK_THROWS_WITH(rig.open(o), Catch::Contains("the robot refused our HELLO: wrong or missing shared secret (--secret-file)"));
  CHECK(rig.board.hellos == 1);
  CHECK_THROWS_WITH(rig.open(), Catch::Contains("wrong or missing shared secret"));
}

TEST_CASE("a robot in use names its owner and --take-over takes it", "[link][auth]") {
  BoardScript script;
  script.owner_addr = 0xC0A80114u;  // 192.168.1.20
  script.owner_port = 50123;
  Rig rig(script);
  CHECK_THROWS_WITH(rig.open(), Catch::Contains("the robot is in use by 192.168.1.20:50123 (hostd --take-over takes it)"));
  CHECK(rig.board.hellos == 1);
  SessionOptions o = quick_options();
  o.take_over = true;
  auto session = rig.open(o);
  CHECK(session->command(nudge(1)).positions.size() == 2);
}

TEST_CASE("host heartbeats go out at least every 40 ms, so the board's watchdog survives loss", "[link][session]") {
  Rig rig;
  const SessionOptions o = quick_options();  // the default heartbeat period
  CHECK(o.heartbeat_period <= 40ms);
  auto session = rig.open(o);
  const int before = rig.board.host_heartbeats;
  session->idle(500ms);
  CHECK(rig.board.host_heartbeats - before == 20);
  CHECK(rig.board.longest_host_gap_ms == 25);
}

TEST_CASE("a port away longer than one re-open deadline is re-opened on the next try", "[link][session]") {
  Rig first;
  Rig second({}, &first.clock);
  const SessionOptions o = quick_options();
  auto back_at = gaitlab::host::Clock::time_point::max();
  int opens = 0;
  auto session = Session::open(
      [&]() -> std::unique_ptr<gaitlab::host::Transport> {
        ++opens;
        if (opens == 1) return first.wire.open();
        if (first.clock.now() < back_at) throw LinkError("cannot open serial port: no such port");
        return second.wire.open();
      },
      o);
  CHECK(session->command(nudge(1)).positions.size() == 2);
  // Up a while, so that the new board's first heartbeat (uptime 0, seq 0) is not the old one's.
  session->idle(200ms);
  // Unplugged for 1.5 re-open deadlines: the first re-open gives up, the second finds the port.
  const auto unplugged_at = first.clock.now();
  back_at = unplugged_at + o.first_heartbeat_wait * 3 / 2;
  first.wire.unplug();
  CHECK(session->command(nudge(1)).positions.size() == 2);
  CHECK(session->stats().reconnects == 1);
  CHECK_THAT(session->stats().last_reconnect_reason, Catch::Contains("re-opening failed"));
  CHECK(second.board.hellos == 1);
  // Tries every 100 ms: the first one at or after back_at found the port.
  CHECK(first.ms_since(unplugged_at) == 1500);
  CHECK(opens == 1 + 11 + 6);  // 0..1000 ms, then 1000..1500 ms
}
