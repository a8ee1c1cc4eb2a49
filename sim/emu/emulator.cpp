#include "sim/emu/emulator.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/frame.hpp"
#include "firmware/core/node.hpp"
#include "sim/emu/sim_hal.hpp"

namespace gaitlab::sim {
namespace {

node::BoardInfo mega_board_info() {
  node::BoardInfo info{};
  info.robot = proto::RobotKind::Mega;
  info.fw_major = 0;
  info.fw_minor = 1;
  info.fw_patch = 0;
  info.reset_cause = 0;  // the emulator has no MCUSR
  info.sensor = proto::SensorKind::Adxl345;
  info.accel_lsb_per_g = 256;
  info.up_axis = 0;  // the ADXL345's +X points up (mega_model.hpp)
  info.up_sign = 1;
  info.joint_count = MegaModel::kJoints;
  for (int i = 0; i < MegaModel::kJoints; ++i) {
    info.joints[i].kind = proto::JointKind::StepperSteps;
    info.joints[i].min = MegaModel::kJointLimits[i].min_steps;
    info.joints[i].max = MegaModel::kJointLimits[i].max_steps;
  }
  return info;
}

}  // namespace

struct Emulator::Impl {
  MegaModel model;
  SimHal hal;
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
      : model(MegaParams{}, o.seed), hal(model), node(hal, mega_board_info(), config) {}
};

namespace {

node::NodeConfig config_for(const EmuOptions& o) {
  node::NodeConfig c;
  c.heartbeat_timeout_ms = o.heartbeat_timeout_ms;
  return c;
}

const EmuOptions& validated(const EmuOptions& o) {
  if (o.robot != "mega") throw std::invalid_argument("unknown robot '" + o.robot + "' (known: mega)");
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

const MegaModel& Emulator::model() const { return impl_->model; }

double Emulator::sim_time_s() const { return static_cast<double>(impl_->hal.now_us()) * 1e-6; }

uint64_t Emulator::physics_steps() const { return impl_->model.step_count(); }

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
    const double dt = impl_->model.dt();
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
