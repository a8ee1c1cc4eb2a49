#pragma once
// The scripted FakeBoard on a SimWire: a session and its board in one simulated time, for the
// session tests. Nothing here sleeps; a test lets time pass with Session::idle or idle_until.
#include <chrono>
#include <functional>
#include <memory>

#include "fake_board.hpp"
#include "host/link/session.hpp"
#include "sim_wire.hpp"

namespace gaitlab::test {

struct SimRig : SimDevice {
  host::SimClock own_clock;
  host::SimClock& clock;  // own_clock, or another rig's: two ports of one machine
  std::shared_ptr<LinkFaults> faults = std::make_shared<LinkFaults>();
  SimWire wire{clock, faults};
  FakeBoard board;

  explicit SimRig(const BoardScript& script = {}, host::SimClock* shared_clock = nullptr)
      : clock(shared_clock ? *shared_clock : own_clock),
        board(script, [this](const uint8_t* data, size_t len) { wire.to_host(data, len); }) {
    wire.attach(*this);
  }
  void receive(const uint8_t* data, size_t len, host::Clock::time_point now) override { board.receive(data, len, now); }
  void tick(host::Clock::time_point now) override { board.tick(now); }
  std::unique_ptr<host::Session> open(const host::SessionOptions& o) { return host::Session::open(wire.open(), o); }
  // Simulated milliseconds since `t0`.
  long long ms_since(host::Clock::time_point t0) const {
    return std::chrono::duration_cast<std::chrono::milliseconds>(clock.now() - t0).count();
  }
};

// Lets the session idle a millisecond at a time until `done` holds or `limit` has passed; returns
// whether it held.
inline bool idle_until(host::Session& session, const std::function<bool()>& done, std::chrono::milliseconds limit) {
  for (auto left = limit; left.count() > 0; --left) {
    if (done()) return true;
    session.idle(std::chrono::milliseconds(1));
  }
  return done();
}

}  // namespace gaitlab::test
