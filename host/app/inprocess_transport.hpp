#pragma once
// The emulator inside hostd: the same node core and ODE model as gaitlab-emu, reached through the same
// framed bytes, without a pty or a second process.
#include <memory>
#include <string>

#include "host/link/transport.hpp"

namespace gaitlab::host {

// Throws std::invalid_argument naming an unknown robot.
std::unique_ptr<Transport> make_inprocess_transport(const std::string& robot, uint64_t seed);

}  // namespace gaitlab::host
