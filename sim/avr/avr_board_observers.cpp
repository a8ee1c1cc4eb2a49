// AvrBoard's protocol observers: what the firmware's frames say (sessions, faults, its counters)
// set against what the pins show.
#include <string>

#include "common/frame.hpp"
#include "sim/avr/avr_board.hpp"

namespace gaitlab::sim {

namespace proto = gaitlab::proto;

void AvrBoard::on_firmware_frame(const proto::Frame& f) {
  switch (f.header.type) {
    case proto::MsgType::Capabilities: {
      proto::Capabilities caps{};
      if (proto::decode_frame(f, caps)) {
        ++sessions_;
        emit({{"event", "session"}, {"nonce", caps.nonce_echo}, {"reset_cause", caps.reset_cause},
              {"firmware", std::to_string(caps.fw_major) + "." + std::to_string(caps.fw_minor) + "." +
                               std::to_string(caps.fw_patch)}});
      }
      break;
    }
    case proto::MsgType::Nack: {
      proto::Nack nack{};
      if (proto::decode_frame(f, nack) &&
          (nack.status == proto::Status::VersionMismatch || nack.status == proto::Status::SchemaMismatch)) {
        emit({{"event", "session_refused"}, {"host_version", nack.host_version}});
      }
      break;
    }
    case proto::MsgType::Heartbeat: {
      proto::Heartbeat hb{};
      if (!proto::decode_frame(f, hb)) break;
      // Uptime going backwards means the MCU restarted (watchdog, crash into the reset vector).
      if (seen_heartbeat_ && hb.uptime_ms < last_uptime_ms_) note_reset("uptime_went_back");
      seen_heartbeat_ = true;
      last_uptime_ms_ = hb.uptime_ms;
      if (hb.bad_frames != last_bad_frames_) {
        last_bad_frames_ = hb.bad_frames;
        emit({{"event", "bad_frame"}, {"count", hb.bad_frames}});
      }
      if (hb.rx_overruns != last_rx_overruns_) {
        last_rx_overruns_ = hb.rx_overruns;
        emit({{"event", "rx_overrun"}, {"count", hb.rx_overruns}});
      }
      const auto state = static_cast<uint8_t>(hb.state);
      if (last_state_ == static_cast<uint8_t>(proto::NodeState::Estopped) &&
          state != static_cast<uint8_t>(proto::NodeState::Estopped)) {
        emit({{"event", "estop_cleared"}});
      }
      last_state_ = state;
      break;
    }
    case proto::MsgType::Fault: {
      proto::Fault fault{};
      if (!proto::decode_frame(f, fault)) break;
      if (fault.code == proto::FaultCode::LinkTimeout) {
        link_timeout_pending_ = true;
        link_timeout_cycle_ = cycles();
        check_link_timeout();
      } else if (fault.code == proto::FaultCode::Estop) {
        emit({{"event", "estop"}, {"reason", fault.detail}});
      } else {
        emit({{"event", "fault"}, {"code", proto::fault_name(fault.code)}, {"detail", fault.detail}});
      }
      break;
    }
    default:
      break;
  }
}

// The FAULT frame says the firmware decided; the pins say whether the motors really stopped. The
// event waits (up to 1 s of simulated time) for the coils, and reports "on" if they never went low.
void AvrBoard::check_link_timeout() {
  if (!link_timeout_pending_) return;
  const bool off = !coils_energised();
  const uint64_t waited = cycles() - link_timeout_cycle_;
  if (!off && waited < kClockHz) return;
  link_timeout_pending_ = false;
  const double to_ms = 1000.0 / kClockHz;
  const double silent_ms = static_cast<double>(link_timeout_cycle_ - last_host_frame_cycle_) * to_ms;
  const double coils_off_ms =
      last_coil_low_cycle_ > last_host_frame_cycle_ ? static_cast<double>(last_coil_low_cycle_ - last_host_frame_cycle_) * to_ms : 0.0;
  nlohmann::json e = {{"event", "link_timeout"}, {"motors", off ? "off" : "on"}, {"silent_ms", silent_ms}};
  if (off) e["coils_off_ms"] = coils_off_ms;
  emit(e);
}

}  // namespace gaitlab::sim
