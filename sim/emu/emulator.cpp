#include "sim/emu/emulator.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/frame.hpp"
#include "firmware/core/node.hpp"
#include "firmware/pi/brat_config.hpp"
#include "sim/emu/brat_sim_hal.hpp"
#include "sim/emu/sim_hal.hpp"

namespace gaitlab::sim {

std::array<proto::JointSpec, 6> brat_default_limits() {
  // brat-node's own default wiring (firmware/pi/brat.json): the emulated board reports what the
  // real one does out of the box.
  const pi::BratConfig config = pi::default_brat_config();
  std::array<proto::JointSpec, 6> limits{};
  for (size_t j = 0; j < limits.size(); ++j) {
    limits[j] = {proto::JointKind::ServoMicros, static_cast<int16_t>(config.joints[j].min_us),
                 static_cast<int16_t>(config.joints[j].max_us)};
  }
  return limits;
}

namespace {

// The robot behind the node: exactly one model, and the HAL over it.
struct SimRobot {
  std::unique_ptr<MegaModel> mega;
  std::unique_ptr<BratModel> brat;
  std::unique_ptr<SimHalBase> hal;
};

SimRobot make_robot(const EmuOptions& o) {
  SimRobot r;
  if (o.robot == "mega") {
    MegaParams params;
    params.pushes.enabled = o.pushes;
    r.mega = std::make_unique<MegaModel>(params, o.seed);
    r.hal = std::make_unique<MegaSimHal>(*r.mega);
  } else {
    r.brat = std::make_unique<BratModel>(BratConfig{}, o.seed);
    r.hal = std::make_unique<BratSimHal>(*r.brat, brat_default_limits());
  }
  return r;
}

}  // namespace

struct Emulator::Impl {
  SimRobot robot;
  SimHalBase& hal;
  node::Node node;
  proto::FrameReceiver host_tap;  // reads the host's frames only to report HELLO nonces
  uint32_t last_nonce = 0;
  proto::FrameWriter keepalive_writer;
  double realtime_debt_s = 0.0;
  double idle_debt_us = 0.0;
  // The node's receiver is between frames: only then may a keepalive frame be queued behind the
  // host's bytes without splicing into a frame the host is half-way through.
  bool host_at_boundary = true;
  std::function<void(const nlohmann::json&)> sink;

  Impl(const EmuOptions& o, const node::NodeConfig& config)
      : robot(make_robot(o)), hal(*robot.hal), node(hal, hal.board_info(), config) {}
};

namespace {

node::NodeConfig config_for(const EmuOptions& o) {
  node::NodeConfig c;
  c.heartbeat_timeout_ms = o.heartbeat_timeout_ms;
  return c;
}

const EmuOptions& validated(const EmuOptions& o) {
  if (o.robot != "mega" && o.robot != "brat") {
    throw std::invalid_argument("unknown robot '" + o.robot + "' (known: mega, brat)");
  }
  if (o.pushes && o.robot != "mega") {
    throw std::invalid_argument("pushes are the Mega's world; robot '" + o.robot + "' has none");
  }
  return o;
}

}  // namespace

Emulator::Emulator(const EmuOptions& options)
    : options_(validated(options)), impl_(std::make_unique<Impl>(options_, config_for(options_))) {
  impl_->hal.set_event_callback([this](node::Event e, uint16_t detail) {
    using node::Event;
    switch (e) {
      case Event::SessionStarted: emit({{"event", "session"}, {"nonce", impl_->last_nonce}}); break;
      case Event::SessionRefused: emit({{"event", "session_refused"}, {"host_version", detail}}); break;
      case Event::LinkTimeout:
        emit({{"event", "link_timeout"}, {"motors", "off"}, {"silent_ms", detail}});
        break;
      case Event::Estop: emit({{"event", "estop"}, {"reason", detail}}); break;
      case Event::EstopCleared: emit({{"event", "estop_cleared"}}); break;
      case Event::BadFrame: emit({{"event", "bad_frame"}, {"count", detail}}); break;
      case Event::Fault:
        emit({{"event", "fault"}, {"code", proto::fault_name(static_cast<proto::FaultCode>(detail))}});
        break;
      case Event::Clamped: emit({{"event", "clamped"}, {"mask", detail}}); break;
    }
  });
  poll_node();  // the first poll sends the power-on heartbeat
}

Emulator::~Emulator() = default;

void Emulator::emit(nlohmann::json event) {
  if (!impl_->sink) return;
  event["sim_time_s"] = sim_time_s();
  impl_->sink(event);
}

void Emulator::set_event_sink(std::function<void(const nlohmann::json&)> sink) { impl_->sink = std::move(sink); }

void Emulator::poll_node() { impl_->node.poll(); }

void Emulator::receive_from_host(const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; ++i) {
    if (impl_->host_tap.push(data[i]) && impl_->host_tap.frame().header.type == proto::MsgType::Hello) {
      proto::Hello hello;
      if (proto::decode_frame(impl_->host_tap.frame(), hello)) impl_->last_nonce = hello.nonce;
    }
  }
  if (len > 0) impl_->host_at_boundary = data[len - 1] == proto::kDelimiter;
  impl_->hal.push_from_host(data, len);
  poll_node();
}

size_t Emulator::take_for_host(uint8_t* out, size_t cap) { return impl_->hal.take_for_host(out, cap); }

bool Emulator::executing() const { return impl_->node.state() == proto::NodeState::Executing; }

const MegaModel& Emulator::mega_model() const {
  if (!impl_->robot.mega) throw std::logic_error("emulator: robot " + options_.robot + " has no MegaModel");
  return *impl_->robot.mega;
}

BratModel& Emulator::brat_model() {
  if (!impl_->robot.brat) throw std::logic_error("emulator: robot " + options_.robot + " has no BratModel");
  return *impl_->robot.brat;
}

double Emulator::physics_dt_s() const { return impl_->hal.dt_s(); }

void Emulator::reset_world(uint64_t seed) {
  BratModel& model = brat_model();
  static_cast<BratSimHal&>(impl_->hal).stand_neutral();
  model.reset(seed);
}

double Emulator::sim_time_s() const { return static_cast<double>(impl_->hal.now_us()) * 1e-6; }

uint64_t Emulator::now_us() const { return impl_->hal.now_us(); }

uint64_t Emulator::run_until_us(uint64_t until_us) {
  while (impl_->hal.now_us() < until_us && impl_->hal.pending_for_host() == 0) {
    impl_->hal.step_physics();
    poll_node();
  }
  return impl_->hal.now_us();
}

uint64_t Emulator::physics_steps() const { return impl_->hal.physics_steps(); }

void Emulator::run_command_lockstep() {
  const uint64_t period_us = static_cast<uint64_t>(impl_->node.config().heartbeat_period_ms) * 1000;
  uint64_t last_keepalive_us = impl_->hal.now_us();
  const double deadline_s = sim_time_s() + kMaxLockstepCommandS;
  while (executing() && sim_time_s() < deadline_s) {
    impl_->hal.step_physics();
    if (impl_->host_at_boundary && impl_->hal.now_us() - last_keepalive_us >= period_us) {
      last_keepalive_us = impl_->hal.now_us();
      proto::Heartbeat hb{};
      uint8_t buf[proto::kMaxWireFrame];
      const size_t n = impl_->keepalive_writer.write(hb, buf, sizeof buf);
      impl_->hal.push_from_host(buf, n);
    }
    poll_node();
  }
}

void Emulator::advance(double wall_elapsed_s) {
  if (wall_elapsed_s < 0.0) wall_elapsed_s = 0.0;
  if (options_.realtime) {
    impl_->realtime_debt_s = std::min(impl_->realtime_debt_s + wall_elapsed_s, kMaxRealtimeCatchUpS);
    const double dt = impl_->hal.dt_s();
    while (impl_->realtime_debt_s >= dt) {
      impl_->realtime_debt_s -= dt;
      impl_->hal.step_physics();
      poll_node();
    }
    return;
  }
  if (executing()) run_command_lockstep();
  // Idle: the clock follows the wall in steps of at most 1 ms so the node's timers fire on time;
  // physics stays frozen.
  impl_->idle_debt_us += wall_elapsed_s * 1e6;
  while (impl_->idle_debt_us >= 1.0) {
    const double chunk = std::min(impl_->idle_debt_us, 1000.0);
    const uint64_t us = static_cast<uint64_t>(chunk);
    impl_->idle_debt_us -= static_cast<double>(us);
    impl_->hal.advance_clock_us(us);
    poll_node();
    // A frame queued earlier (e.g. by a caller that pushed several) may have started a command.
    if (executing()) run_command_lockstep();
  }
}

}  // namespace gaitlab::sim
