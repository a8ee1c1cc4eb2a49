#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "firmware/mega/stepper_bank.hpp"
#include "sim/emu/emulator.hpp"

namespace proto = gaitlab::proto;
using gaitlab::sim::EmuOptions;
using gaitlab::sim::Emulator;
using gaitlab::mega::StepperBank;

namespace {

// The host's side of the link, as hostd would run it: a writer and a receiver.
struct Host {
  explicit Host(Emulator& e) : emu(e) {}
  Emulator& emu;
  proto::FrameWriter writer;
  proto::FrameReceiver receiver;
  std::vector<proto::Frame> frames;

  template <typename T>
  void send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = writer.write(msg, buf, sizeof buf);
    REQUIRE(n > 0);
    emu.receive_from_host(buf, n);
  }
  void drain() {
    uint8_t buf[256];
    for (size_t n; (n = emu.take_for_host(buf, sizeof buf)) > 0;) {
      for (size_t i = 0; i < n; ++i) {
        if (receiver.push(buf[i])) frames.push_back(receiver.frame());
      }
    }
  }
  template <typename T>
  bool find(T& out) {
    for (const auto& f : frames) {
      if (proto::decode_frame(f, out)) return true;
    }
    return false;
  }
  void handshake(uint32_t nonce) {
    send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, nonce, 0, {}});
    drain();
  }
};

proto::SensorSample run_command(Host& host, const proto::JointCommand& cmd) {
  host.frames.clear();
  host.send(cmd);
  host.emu.advance(0.0);
  host.drain();
  proto::SensorSample sample{};
  REQUIRE(host.find(sample));
  return sample;
}

proto::JointCommand relative(int joint, int16_t steps) {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.count = 6;
  cmd.targets[joint] = steps;
  return cmd;
}

// How long the firmware's StepperBank, on its own and ticked at its real rate, takes from rest to
// arrive at `targets` (full steps from 0), at `rate` full steps/s. The node (the same code on the
// board) then ends the command then, or at duration_ms if that is later.
double bank_move_s(const int16_t targets[6], uint16_t duration_ms = 0,
                   int32_t rate = StepperBank::kDefaultRateFullStepsPerS) {
  StepperBank bank;
  REQUIRE(bank.set_rate_limit(rate));
  bank.move(targets, 6, duration_ms);
  long ticks = 0;
  while (bank.busy() && ticks < 60L * StepperBank::kTickHz) {
    bank.tick();
    ++ticks;
  }
  return static_cast<double>(ticks) / StepperBank::kTickHz;
}

// The same move through the emulator, as hostd sends it: from the command to the sample, in
// simulated time.
double emulator_move_s(Host& host, const proto::JointCommand& cmd) {
  const double t0 = host.emu.sim_time_s();
  run_command(host, cmd);
  return host.emu.sim_time_s() - t0;
}

}  // namespace

TEST_CASE("an unknown robot is refused with its name") {
  EmuOptions o;
  o.robot = "hexapod";
  try {
    Emulator emu(o);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("hexapod") != std::string::npos);
  }
}

TEST_CASE("pushes are the Mega's world: a BRAT with pushes is refused, naming it") {
  EmuOptions o;
  o.robot = "brat";
  o.pushes = true;
  CHECK_THROWS_AS(Emulator(o), std::invalid_argument);
  CHECK_THROWS_WITH(Emulator(o), Catch::Contains("pushes") && Catch::Contains("brat"));
}

TEST_CASE("a HELLO in-process is answered with the Mega's capabilities") {
  Emulator emu(EmuOptions{});
  std::vector<nlohmann::json> events;
  emu.set_event_sink([&](const nlohmann::json& e) { events.push_back(e); });
  Host host(emu);
  host.handshake(0xC0FFEE);
  proto::Capabilities caps{};
  REQUIRE(host.find(caps));
  CHECK(caps.nonce_echo == 0xC0FFEEu);
  CHECK(caps.robot == proto::RobotKind::Mega);
  CHECK(caps.sensor == proto::SensorKind::Adxl345);
  CHECK(caps.accel_lsb_per_g == 256);
  CHECK(caps.heartbeat_timeout_ms == 250);
  REQUIRE(caps.joint_count == 6);
  for (int i = 0; i < 6; ++i) {
    CHECK(caps.joints[i].kind == proto::JointKind::StepperSteps);
    CHECK(caps.joints[i].min == gaitlab::sim::MegaModel::kJointLimits[i].min_steps);
    CHECK(caps.joints[i].max == gaitlab::sim::MegaModel::kJointLimits[i].max_steps);
  }
  REQUIRE(!events.empty());
  CHECK(events.back()["event"] == "session");
  CHECK(events.back()["nonce"] == 0xC0FFEE);
  CHECK(events.back().contains("sim_time_s"));
}

TEST_CASE("a silent host gets FAULT link_timeout after the heartbeat timeout of advance") {
  EmuOptions o;
  SECTION("default 250 ms") {}
  SECTION("--heartbeat-timeout-ms 300, the longest a board allows") { o.heartbeat_timeout_ms = 300; }
  Emulator emu(o);
  std::vector<nlohmann::json> events;
  emu.set_event_sink([&](const nlohmann::json& e) { events.push_back(e); });
  Host host(emu);
  host.handshake(1);
  const double t0 = emu.sim_time_s();
  proto::Fault fault{};
  double at_s = 0.0;
  for (int ms = 0; ms < 2000 && !host.find(fault); ++ms) {
    emu.advance(0.001);
    host.drain();
    at_s = emu.sim_time_s() - t0;
  }
  REQUIRE(fault.code == proto::FaultCode::LinkTimeout);
  CHECK(at_s == Approx(o.heartbeat_timeout_ms / 1000.0).margin(0.003));
  CHECK(fault.detail >= o.heartbeat_timeout_ms);
  proto::Heartbeat hb{};
  CHECK(host.find(hb));  // heartbeats flowed while the host was silent
  bool reported = false;
  for (const auto& e : events) reported |= e["event"] == "link_timeout" && e["motors"] == "off";
  CHECK(reported);
}

TEST_CASE("a relative 10-step command moves the joint and returns one sample") {
  Emulator emu(EmuOptions{});
  Host host(emu);
  host.handshake(2);
  const double before = emu.mega_model().joint_angle_rad(1);
  const auto sample = run_command(host, relative(1, 10));
  CHECK_FALSE(emu.executing());
  CHECK(sample.positions[1] == 10);
  CHECK((sample.flags & proto::kSampleMoved) != 0);
  CHECK(sample.accel_raw[0] == Approx(256).margin(15));
  // The sample is taken as the firmware's bank arrives: the rotor is there, the hinge a servo lag
  // (under 1.5 half-steps at the ramp's end speed) behind it.
  CHECK(emu.mega_model().rotor_half_steps(1) == 20);
  constexpr double kRadPerHalfStep = 2 * 3.14159265358979 / 4096;
  CHECK(emu.mega_model().joint_angle_rad(1) - before == Approx(20 * kRadPerHalfStep).margin(1.5 * kRadPerHalfStep));
}

TEST_CASE("a lockstep command longer than the heartbeat timeout completes without a link fault") {
  Emulator emu(EmuOptions{});
  Host host(emu);
  host.handshake(3);
  proto::JointCommand cmd = relative(0, 200);
  cmd.duration_ms = 1000;
  const double t0 = emu.sim_time_s();
  const auto sample = run_command(host, cmd);
  CHECK(sample.positions[0] == 200);
  CHECK(emu.sim_time_s() - t0 >= 1.0);
  proto::Fault fault{};
  CHECK_FALSE(host.find(fault));
}

TEST_CASE("lockstep samples are the same for the same seed and differ for another") {
  auto samples = [](uint64_t seed) {
    EmuOptions o;
    o.seed = seed;
    Emulator emu(o);
    Host host(emu);
    host.handshake(4);
    std::vector<int16_t> out;
    for (int i = 0; i < 8; ++i) {
      // Wall time between commands differs run to run in real use; it must not matter.
      emu.advance(0.001 * (i % 3));
      const auto s = run_command(host, relative(i % 6, static_cast<int16_t>(i % 2 ? 10 : -10)));
      out.insert(out.end(), s.accel_raw, s.accel_raw + 3);
      host.send(proto::Heartbeat{});
    }
    return out;
  };
  CHECK(samples(5) == samples(5));
  CHECK(samples(5) != samples(6));
}

TEST_CASE("ESTOP and a corrupt frame are reported as events") {
  Emulator emu(EmuOptions{});
  std::vector<nlohmann::json> events;
  emu.set_event_sink([&](const nlohmann::json& e) { events.push_back(e); });
  Host host(emu);
  host.handshake(5);
  const uint8_t garbage[] = {0x05, 0x13, 0x37, 0x42, 0x99, 0x00};
  emu.receive_from_host(garbage, sizeof garbage);
  host.send(proto::Estop{3});
  host.drain();
  bool bad_frame = false;
  bool estop = false;
  for (const auto& e : events) {
    bad_frame |= e["event"] == "bad_frame" && e["count"] == 1;
    estop |= e["event"] == "estop" && e["reason"] == 3;
  }
  CHECK(bad_frame);
  CHECK(estop);
  CHECK_FALSE(emu.mega_model().energised());
}

TEST_CASE("a duration longer than the rate-limited move spreads the move over it") {
  // Realtime mode, so the test can look at the joint half-way through the command.
  EmuOptions o;
  o.realtime = true;
  Emulator emu(o);
  Host host(emu);
  host.handshake(6);
  // 50 steps at the 500 steps/s limit would take 0.1 s; asked for 0.5 s, the joint is about
  // half-way at 0.25 s, and arrives by the end.
  proto::JointCommand cmd = relative(2, 50);
  cmd.duration_ms = 500;
  host.send(cmd);
  constexpr double kFullMoveRad = 50 * 2 * 3.14159265358979 / 2048;
  const double start = emu.mega_model().joint_angle_rad(2);
  auto run_ms = [&](int ms) {
    for (int i = 0; i < ms / 10; ++i) {
      emu.advance(0.01);
      if (i % 5 == 4) host.send(proto::Heartbeat{});  // a live host, or the watchdog stops the move
    }
  };
  run_ms(250);
  const double half_way = (emu.mega_model().joint_angle_rad(2) - start) / kFullMoveRad;
  CHECK(half_way > 0.35);
  CHECK(half_way < 0.65);
  CHECK(emu.executing());
  run_ms(350);
  CHECK_FALSE(emu.executing());
  CHECK(emu.mega_model().joint_angle_rad(2) - start == Approx(kFullMoveRad).margin(0.002));
}

TEST_CASE("in realtime mode physics follows the wall time passed to advance") {
  EmuOptions o;
  o.realtime = true;
  Emulator emu(o);
  const uint64_t before = emu.physics_steps();
  for (int i = 0; i < 10; ++i) emu.advance(0.01);
  CHECK(emu.physics_steps() - before == Approx(100).margin(1));
  CHECK(emu.sim_time_s() == Approx(0.1).margin(0.002));
}

TEST_CASE("a pose that tilts the body beyond the board's tilt limit raises FAULT tilt") {
  Emulator emu(EmuOptions{});
  std::vector<nlohmann::json> events;
  emu.set_event_sink([&](const nlohmann::json& e) { events.push_back(e); });
  Host host(emu);
  host.handshake(7);
  host.send(proto::ConfigSet{proto::ConfigKey::TiltLimitDeg, 5});
  proto::JointCommand level = relative(0, 10);
  run_command(host, level);
  proto::Fault fault{};
  REQUIRE_FALSE(host.find(fault));  // standing: within 5 degrees

  proto::JointCommand bend{};
  bend.mode = proto::CommandMode::AbsoluteSteps;
  bend.count = 6;
  // One knee bent by 70 degrees: its foot lifts and the leg's mass swings back (about 14 deg).
  const int16_t pose[6] = {0, -400, 0, 0, 0, 0};
  for (int i = 0; i < 6; ++i) bend.targets[i] = pose[i];
  // Held 0.4 s past the knee's arrival (0.87 s): the body swings back after the firmware's bank
  // arrives, and in lockstep the physics runs only while a command does.
  bend.duration_ms = 1300;
  host.frames.clear();
  host.send(bend);
  emu.advance(0.0);
  host.drain();
  REQUIRE(host.find(fault));
  CHECK(fault.code == proto::FaultCode::Tilt);
  CHECK(fault.detail >= 5);
  bool reported = false;
  for (const auto& e : events) reported |= e["event"] == "fault" && e["code"] == "tilt";
  CHECK(reported);
}

TEST_CASE("10-, 20- and 100-step moves take the firmware StepperBank's time in the emulator, within 2 %") {
  // The bank is ticked inside each 1 ms physics step and the node sees the arrival at the step's
  // end: never earlier than the bank, at most one step later (1.6 % of the shortest move, 62 ms).
  struct Case {
    int16_t steps;
    double bank_s;  // measured once, so a change of the firmware's ramp shows here too
  };
  for (const Case c : {Case{10, 0.062}, Case{20, 0.095}, Case{100, 0.274}}) {
    for (int joint : {1, 5}) {
      CAPTURE(c.steps, joint);
      Emulator emu(EmuOptions{});
      Host host(emu);
      host.handshake(8);
      int16_t targets[6] = {0, 0, 0, 0, 0, 0};
      targets[joint] = c.steps;
      const double bank_s = bank_move_s(targets);
      CHECK(bank_s == Approx(c.bank_s).margin(0.0005));
      const double emu_s = emulator_move_s(host, relative(joint, c.steps));
      CHECK(std::abs(emu_s - bank_s) <= 0.02 * bank_s);
      CHECK(emu_s > bank_s - 1e-9);
      CHECK(emu_s < bank_s + 0.001 + 1e-9);
      // ...and the way back, from a standstill at the target, takes the same time.
      const double back_s = emulator_move_s(host, relative(joint, static_cast<int16_t>(-c.steps)));
      CHECK(std::abs(back_s - bank_s) <= 0.02 * bank_s);
    }
  }
}

TEST_CASE("the emulator's moves keep the firmware's timing at another rate limit, with a duration, and six joints at once") {
  Emulator emu(EmuOptions{});
  Host host(emu);
  host.handshake(9);
  SECTION("250 full steps/s set over the link") {
    host.send(proto::ConfigSet{proto::ConfigKey::StepRateHz, 250});
    host.drain();
    const int16_t targets[6] = {0, 0, 0, 40, 0, 0};
    const double bank_s = bank_move_s(targets, 0, 250);
    CHECK(emulator_move_s(host, relative(3, 40)) == Approx(bank_s).margin(0.001));
  }
  SECTION("a 50-step move asked to take 500 ms") {
    proto::JointCommand cmd = relative(2, 50);
    cmd.duration_ms = 500;
    const int16_t targets[6] = {0, 0, 50, 0, 0, 0};
    const double bank_s = bank_move_s(targets, 500);
    CHECK(bank_s == Approx(0.5).margin(0.05));
    CHECK(emulator_move_s(host, cmd) == Approx(std::max(bank_s, 0.5)).margin(0.001));
  }
  SECTION("six joints, different distances") {
    proto::JointCommand cmd{};
    cmd.mode = proto::CommandMode::AbsoluteSteps;
    cmd.count = 6;
    const int16_t targets[6] = {30, -80, 10, 0, 120, -5};
    for (int i = 0; i < 6; ++i) cmd.targets[i] = targets[i];
    const double bank_s = bank_move_s(targets);
    CHECK(emulator_move_s(host, cmd) == Approx(bank_s).margin(0.001));
  }
}
