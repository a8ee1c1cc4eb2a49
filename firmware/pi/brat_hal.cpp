#include "firmware/pi/brat_hal.hpp"

#include <algorithm>
#include <chrono>

namespace gaitlab::pi {

node::BoardInfo brat_board_info(const BratConfig& config) {
  node::BoardInfo info{};
  info.robot = proto::RobotKind::Brat;
  info.fw_major = kFwMajor;
  info.fw_minor = kFwMinor;
  info.fw_patch = kFwPatch;
  info.reset_cause = 0;  // a Linux process has no reset-cause register
  info.sensor = proto::SensorKind::Mpu6050;
  info.accel_lsb_per_g = mpu6050::kLsbPerG;
  info.up_axis = 2;  // mounted level, +Z up (docs/brat.md)
  info.up_sign = 1;
  const size_t n = std::min<size_t>(config.joints.size(), proto::kMaxJoints);
  info.joint_count = static_cast<uint8_t>(n);
  for (size_t i = 0; i < n; ++i) {
    info.joints[i].kind = proto::JointKind::ServoMicros;
    info.joints[i].min = static_cast<int16_t>(config.joints[i].min_us);
    info.joints[i].max = static_cast<int16_t>(config.joints[i].max_us);
  }
  return info;
}

std::string describe_event(node::Event event, uint16_t detail) {
  switch (event) {
    case node::Event::SessionStarted: return "session started";
    case node::Event::SessionRefused:
      return "session refused: host speaks protocol version " + std::to_string(detail);
    case node::Event::LinkTimeout:
      return "link timeout: " + std::to_string(detail) + " ms without a valid frame, holding pose";
    case node::Event::Estop: return "estop (reason " + std::to_string(detail) + ")";
    case node::Event::EstopCleared: return "estop cleared";
    case node::Event::BadFrame: return "bad frame (" + std::to_string(detail) + " dropped so far)";
    case node::Event::Fault:
      return std::string("fault: ") + proto::fault_name(static_cast<proto::FaultCode>(detail));
    case node::Event::Clamped: return "command clamped (joint mask " + std::to_string(detail) + ")";
  }
  return "event " + std::to_string(static_cast<int>(event));
}

BratHal::BratHal(const BratConfig& config, Ssc32Driver& ssc32, Mpu6050* imu, ClockUs clock)
    : config_(config), ssc32_(ssc32), imu_(imu), clock_(std::move(clock)) {
  if (!clock_) {
    const auto start = std::chrono::steady_clock::now();
    clock_ = [start] {
      return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                       std::chrono::steady_clock::now() - start)
                                       .count());
    };
  }
  for (const JointConfig& j : config_.joints) channels_.push_back(j.channel);
  // Until QP has answered, the best guess of a pose is neutral.
  last_positions_.assign(config_.joints.size(), static_cast<int16_t>(kNeutralUs));
}

size_t BratHal::serial_read(uint8_t* buf, size_t cap) {
  const size_t n = std::min(cap, from_host_.size());
  std::copy_n(from_host_.begin(), n, buf);
  from_host_.erase(from_host_.begin(), from_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

size_t BratHal::serial_tx_free() {
  return to_host_.size() >= kMaxPendingForHost ? 0 : kMaxPendingForHost - to_host_.size();
}

size_t BratHal::serial_write(const uint8_t* data, size_t len) {
  to_host_.insert(to_host_.end(), data, data + len);
  return len;
}

void BratHal::push_from_host(const uint8_t* data, size_t len) {
  from_host_.insert(from_host_.end(), data, data + len);
}

size_t BratHal::take_for_host(uint8_t* out, size_t cap) {
  const size_t n = std::min(cap, to_host_.size());
  std::copy_n(to_host_.begin(), n, out);
  to_host_.erase(to_host_.begin(), to_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void BratHal::note_reply(Ssc32Status status) {
  if (status == Ssc32Status::Ok) {
    if (!controller_ok_) log("ssc32: answering again");
    controller_ok_ = true;
    return;
  }
  note_write(status);
}

void BratHal::note_write(Ssc32Status status) {
  if (status == Ssc32Status::Ok) return;
  last_error_ = status;
  if (!controller_ok_) return;
  controller_ok_ = false;
  controller_fault_pending_ = true;
  log(std::string("ssc32: ") + ssc32_status_name(status));
}

void BratHal::joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) {
  std::vector<ChannelPulse> group;
  const size_t n = std::min<size_t>(count, config_.joints.size());
  for (size_t i = 0; i < n; ++i) {
    group.push_back({config_.joints[i].channel, logical_to_pulse(config_.joints[i], targets[i])});
  }
  note_write(ssc32_.move(group, duration_ms));
  moving_ = true;
  // The controller needs a moment to start the move: the first Q waits one poll interval.
  last_busy_poll_us_ = clock_();
}

bool BratHal::joints_busy() {
  if (!moving_) return false;
  const uint64_t now = clock_();
  if (now - last_busy_poll_us_ < kBusyPollIntervalUs) return true;
  last_busy_poll_us_ = now;
  bool moving = true;
  const Ssc32Status s = ssc32_.busy(moving);
  note_reply(s);
  // A silent controller keeps the command "running" until service() faults it, so the command
  // gets its NACK Faulted rather than a sample of stale positions. Every such command is faulted,
  // not only the first: after the host clears a fault the controller may still be broken, and a
  // command nobody faults would stay "executing" for ever.
  if (s != Ssc32Status::Ok) {
    controller_fault_pending_ = true;
    return true;
  }
  moving_ = moving;
  return moving_;
}

void BratHal::joints_read(int16_t* positions, uint8_t count) {
  std::vector<int> pulses;
  const Ssc32Status s = ssc32_.read_pulses(channels_, pulses);
  note_reply(s);
  // The positions below are stale: the host hears why with every command that reads them, as with
  // a failed Q (an e-stopped node's commands only read).
  if (s != Ssc32Status::Ok) controller_fault_pending_ = true;
  for (size_t i = 0; i < count; ++i) {
    if (i >= last_positions_.size()) {
      positions[i] = 0;
      continue;
    }
    // A channel that never got a pulse keeps the last known (initially neutral) value.
    if (s == Ssc32Status::Ok && pulses[i] != 0) {
      last_positions_[i] = static_cast<int16_t>(pulse_to_logical(config_.joints[i], pulses[i]));
    }
    positions[i] = last_positions_[i];
  }
}

void BratHal::joints_stop() {
  // Servos hold where they are: a limp BRAT falls over (docs/brat.md).
  note_reply(ssc32_.hold(channels_));
  moving_ = false;
}

bool BratHal::accel_read(int16_t raw[3]) { return imu_ != nullptr && imu_->read_accel(raw); }

void BratHal::on_event(node::Event event, uint16_t detail) {
  if (event == node::Event::SessionStarted) session_started_ = true;
  log(describe_event(event, detail));
}

void BratHal::service(node::Node& node) {
  if (controller_fault_pending_) {
    controller_fault_pending_ = false;
    node.raise_fault(proto::FaultCode::ControllerSilent, static_cast<uint16_t>(last_error_));
  }
  if (session_started_) {
    session_started_ = false;
    // A sensor plugged in since start-up is picked up here; one that vanished is reported.
    if (imu_ == nullptr || imu_->init() != Mpu6050Status::Ok) {
      node.raise_fault(proto::FaultCode::SensorMissing, imu_ != nullptr ? imu_->last_who_am_i() : 0);
    }
  }
}

}  // namespace gaitlab::pi
