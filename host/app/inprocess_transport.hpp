#pragma once
// The emulator inside hostd: the same node core and ODE model as gaitlab-emu, reached through the same
// framed bytes, without a pty or a second process, and on one simulated clock with the session
// (transport clock(): host timers, node clock and physics in lockstep).
#include <functional>
#include <memory>
#include <string>

#include "host/link/transport.hpp"

// Declared only: the Pi build (no ODE) compiles against this header without the simulator's.
namespace gaitlab::sim {
class Emulator;
}  // namespace gaitlab::sim

namespace gaitlab::host {

// The emulator behind an in-process transport, for what only a simulation offers (ground truth,
// standing the robot up). The session drives the same emulator from whichever thread waits on it,
// so every access runs under the transport's lock.
class EmulatorAccess {
 public:
  virtual ~EmulatorAccess() = default;
  virtual void with(const std::function<void(sim::Emulator&)>& fn) = 0;
};

// Throws std::invalid_argument naming an unknown robot. *access, when given, points into the
// transport (valid while it lives). pushes: the Mega's world pushes it (sim::EmuOptions::pushes).
std::unique_ptr<Transport> make_inprocess_transport(const std::string& robot, uint64_t seed,
                                                    EmulatorAccess** access = nullptr, bool pushes = false);

}  // namespace gaitlab::host
