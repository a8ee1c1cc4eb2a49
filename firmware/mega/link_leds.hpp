#pragma once
// The three link LEDs of board_pins.hpp: heartbeat blinks while the main loop runs, session is lit
// while a host session is up, fault is lit from a fault, e-stop or link timeout until the host
// recovers (new session or CLEAR_ESTOP).
#include <stdint.h>

#include "common/messages.hpp"
#include "firmware/core/hal.hpp"
#include "firmware/mega/board_pins.hpp"

namespace gaitlab {
namespace mega {

class LinkLeds {
 public:
  static constexpr uint16_t kBlinkHalfPeriodMs = 500;

  void on_event(node::Event event) {
    switch (event) {
      case node::Event::Fault:
      case node::Event::LinkTimeout:
      case node::Event::Estop:
        fault_ = true;
        break;
      case node::Event::SessionStarted:
      case node::Event::EstopCleared:
        fault_ = false;
        break;
      default:
        break;
    }
  }

  // Port B value for the LED bits (mask: led_mask()).
  uint8_t bits(proto::NodeState state, uint32_t now_ms) const {
    uint8_t b = 0;
    if ((now_ms / kBlinkHalfPeriodMs) & 1) b |= 1 << kLedHeartbeatBit;
    if (state != proto::NodeState::NoSession) b |= 1 << kLedSessionBit;
    if (fault_ || state == proto::NodeState::Faulted || state == proto::NodeState::Estopped) {
      b |= 1 << kLedFaultBit;
    }
    return b;
  }
  static constexpr uint8_t led_mask() {
    return (1 << kLedHeartbeatBit) | (1 << kLedSessionBit) | (1 << kLedFaultBit);
  }

 private:
  bool fault_ = false;
};

}  // namespace mega
}  // namespace gaitlab
