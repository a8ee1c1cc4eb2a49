// The firmware under a flood (issue 10, item 2) and the board's own watchdog (item 1), on the rig
// whose USART0 loses bytes as the ATmega2560's does (sim/avr/uart_line.hpp). Simulated time only.
#include <catch2/catch.hpp>

#include <random>

#include "tests/hil/hil_support.hpp"

using namespace gaitlab::test;
namespace proto = gaitlab::proto;

namespace {

constexpr uint8_t kWdrf = 1 << 3;  // MCUSR's watchdog reset flag, as CAPABILITIES reports it
constexpr double kStepTickHz = 4000.0;

template <typename T>
void append_frame(std::vector<uint8_t>& out, proto::FrameWriter& writer, const T& msg) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = writer.write(msg, buf, sizeof buf);
  REQUIRE(n > 0);
  out.insert(out.end(), buf, buf + n);
}

// Frames of one kind back to back, until `bytes` are on the wire (or `frames` of them).
template <typename T>
std::vector<uint8_t> flood_of(const T& msg, size_t bytes, size_t frames = SIZE_MAX) {
  proto::FrameWriter writer;
  std::vector<uint8_t> out;
  for (size_t i = 0; i < frames && out.size() < bytes; ++i) append_frame(out, writer, msg);
  return out;
}

proto::JointCommand command(uint16_t duration_ms, int16_t steps) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.duration_ms = duration_ms;
  cmd.count = 6;
  for (auto& t : cmd.targets) t = 0;
  for (int j = 0; j < 6; ++j) cmd.targets[j] = steps;
  return cmd;
}

// What the firmware's HEARTBEATs said, in order.
struct HeartbeatLog {
  explicit HeartbeatLog(const InProcessHost& host) : beats(host.received<proto::Heartbeat>()) {}
  bool uptime_rises() const {
    for (size_t i = 1; i < beats.size(); ++i) {
      if (beats[i].uptime_ms < beats[i - 1].uptime_ms) return false;
    }
    return !beats.empty();
  }
  std::vector<proto::Heartbeat> beats;
};

}  // namespace

TEST_CASE("a second of back-to-back frames at line rate neither resets the firmware nor starves its step ISR, and the drops are counted") {
  require_elf();
  constexpr size_t kSecondOfBytes = 25000;  // 1 s at 250000 baud, 10 bits a byte
  std::mt19937 rng(10);
  struct Flood {
    const char* name;
    bool in_session;
    std::vector<uint8_t> bytes;
  };
  std::vector<uint8_t> garbage(kSecondOfBytes);
  for (auto& b : garbage) b = std::uniform_int_distribution<int>(0, 29)(rng) == 0 ? 0 : static_cast<uint8_t>(rng() | 1);
  const std::vector<Flood> floods = {
      {"1000 HEARTBEATs", true, flood_of(proto::Heartbeat{}, SIZE_MAX, 1000)},
      {"HELLOs", true, flood_of(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 5, 0, {}}, kSecondOfBytes)},
      {"CONFIG_GETs", true, flood_of(proto::ConfigGet{proto::ConfigKey::StepRateHz}, kSecondOfBytes)},
      {"JOINT_COMMANDs before any HELLO", false, flood_of(command(0, 0), kSecondOfBytes)},
      {"random garbage", true, garbage},
  };
  for (const auto& flood : floods) {
    SECTION(flood.name) {
      gaitlab::sim::AvrBoard board(firmware_options());
      InProcessHost host(board);
      if (flood.in_session) {
        REQUIRE(host.start_session(1));
      } else {
        host.run(0.3, false);
      }
      const uint64_t ticks_before = board.isr_stats().count;
      const double t0 = board.sim_time_s();
      board.receive_from_host(flood.bytes.data(), flood.bytes.size());
      // The flood on its own: no other host traffic until the wire is empty.
      while (board.rx_backlog() > 0 && board.running()) host.run(0.01, false);
      const double flood_s = board.sim_time_s() - t0;
      INFO(flood.name << ": " << flood.bytes.size() << " bytes in " << flood_s << " s of simulated time, "
                      << board.rx_bytes_lost() << " lost on the wire");
      CHECK(flood_s >= 0.7 * flood.bytes.size() / 25000.0);
      CHECK(board.resets() == 0);
      // The step ISR kept its 4 kHz tick through the flood.
      CHECK(static_cast<double>(board.isr_stats().count - ticks_before) >= 0.98 * kStepTickHz * flood_s);

      // A normal session afterwards, on a board that did not restart.
      host.run(0.3);
      const auto caps = host.start_session(77);
      REQUIRE(caps);
      CHECK(caps->nonce_echo == 77);
      CHECK((caps->reset_cause & kWdrf) == 0);
      host.send(command(0, 4));
      const auto sample = host.run_until<proto::SensorSample>(2.0);
      REQUIRE(sample);
      CHECK(sample->positions[0] == 4);
      host.run(0.25);
      const HeartbeatLog log(host);
      CHECK(log.uptime_rises());
      REQUIRE(!log.beats.empty());
      CHECK(log.beats.back().uptime_ms >= static_cast<uint32_t>(board.sim_time_s() * 1000.0) - 400);
      // Whatever the wire lost, the firmware's own counter saw; garbage is counted as bad frames.
      if (board.rx_bytes_lost() > 0) CHECK(log.beats.back().rx_overruns > 0);
      if (&flood == &floods.back()) CHECK(log.beats.back().bad_frames > 0);
      CHECK(board.resets() == 0);
    }
  }
}

TEST_CASE("a JOINT_COMMAND with a duration while heartbeats stream at the host's cadence costs no rx overrun") {
  // A frame that arrives while the firmware plans the move (an ESTOP included) must not overrun the
  // two-byte USART FIFO: the host's heartbeat timer firing right behind the command is the worst case.
  require_elf();
  gaitlab::sim::AvrBoard board(firmware_options());
  InProcessHost host(board);
  REQUIRE(host.start_session(3));
  size_t answered = 0;
  for (int k = 0; k < 10; ++k) {
    host.send(command(100, k % 2 ? -20 : 20));
    host.send(proto::Heartbeat{});
    if (host.run_until<proto::SensorSample>(1.0)) ++answered;
  }
  host.run(0.2);
  CHECK(answered == 10);
  CHECK(board.rx_bytes_lost() == 0);
  const HeartbeatLog log(host);
  REQUIRE(!log.beats.empty());
  CHECK(log.beats.back().rx_overruns == 0);
  CHECK(log.beats.back().bad_frames == 0);
}

TEST_CASE("the watchdog belongs to the board: a new session starts with 250 ms and 5000 ms is refused") {
  require_elf();
  gaitlab::sim::AvrBoard board(firmware_options());
  InProcessHost host(board);
  REQUIRE(host.start_session(1));
  // A first client sets a longer watchdog and leaves without a word.
  host.send(proto::ConfigSet{proto::ConfigKey::HeartbeatTimeoutMs, 300});
  const auto set = host.run_until<proto::ConfigValue>(1.0);
  REQUIRE(set);
  CHECK(set->status == proto::Status::Ok);
  host.run(1.0, false);

  // The next host gets the board's default, whatever the last one set.
  const auto caps = host.start_session(2);
  REQUIRE(caps);
  CHECK(caps->heartbeat_timeout_ms == 250);
  host.send(proto::ConfigSet{proto::ConfigKey::HeartbeatTimeoutMs, 5000});
  const auto refused = host.run_until<proto::ConfigValue>(1.0);
  REQUIRE(refused);
  CHECK(refused->status == proto::Status::BadValue);
  CHECK(refused->value == 250);

  // With the coils held, only the watchdog can release them.
  host.send(proto::ConfigSet{proto::ConfigKey::HoldCoils, 1});
  REQUIRE(host.run_until<proto::ConfigValue>(1.0));
  host.send(command(0, 10));
  REQUIRE(host.run_until<proto::SensorSample>(2.0));
  REQUIRE(board.coils_energised());
  // The watchdog counts from the last frame: speak once more, then nothing at all.
  host.send(proto::Heartbeat{});
  const double silent_from = board.sim_time_s();
  while (board.coils_energised() && board.sim_time_s() - silent_from < 6.0) board.run_for(0.001);
  const double off_after_ms = (board.sim_time_s() - silent_from) * 1000.0;
  INFO("coils off " << off_after_ms << " ms after the new host fell silent");
  CHECK_FALSE(board.coils_energised());
  CHECK(off_after_ms >= 240.0);
  CHECK(off_after_ms <= 300.0);
}
