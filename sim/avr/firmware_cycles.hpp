#pragma once
// `gaitlab-avr-sim cycles`: what the firmware spends per frame, measured cycle by cycle under simavr
// (issue 10), and the highest command rate it sustains. One JSON object.
#include <nlohmann/json.hpp>

#include "sim/avr/avr_board.hpp"

namespace gaitlab::sim {

// Throws std::runtime_error when the ELF has no gaitlab::node::Node::poll symbol to count, or the
// firmware does not start a session.
nlohmann::json measure_firmware_cycles(const AvrSimOptions& options);

}  // namespace gaitlab::sim
