#include "host/app/inprocess_transport.hpp"

#include <algorithm>
#include <chrono>
#include <mutex>

#include "sim/emu/emulator.hpp"

namespace gaitlab::host {

namespace {

// The emulator on the session's own clock: a read that finds nothing runs the board, physics
// included, up to its deadline or the board's next bytes, and the clock follows the board. So
// the host's heartbeats, retransmit timers and watchdog verdicts fall at exact simulated times,
// and no time passes while hostd computes between two calls into the session.
class InProcessTransport final : public Transport, public EmulatorAccess {
 public:
  InProcessTransport(const std::string& robot, uint64_t seed, bool pushes)
      : robot_(robot), emulator_(make_options(robot, seed, pushes)) {
    sync_clock();
  }

  void write(const uint8_t* data, size_t len) override {
    std::lock_guard lock(mutex_);
    emulator_.receive_from_host(data, len);
  }

  size_t read_some(uint8_t* buf, size_t cap, std::chrono::milliseconds timeout) override {
    std::lock_guard lock(mutex_);
    const uint64_t deadline_us = emulator_.now_us() + static_cast<uint64_t>(std::max<int64_t>(0, timeout.count())) * 1000;
    size_t n = emulator_.take_for_host(buf, cap);
    if (n == 0) {
      emulator_.run_until_us(deadline_us);
      n = emulator_.take_for_host(buf, cap);
    }
    sync_clock();
    return n;
  }

  std::string describe() const override { return "emulator (in-process, " + robot_ + ")"; }
  Clock& clock() override { return clock_; }

  void with(const std::function<void(sim::Emulator&)>& fn) override {
    std::lock_guard lock(mutex_);
    fn(emulator_);
  }

 private:
  static sim::EmuOptions make_options(const std::string& robot, uint64_t seed, bool pushes) {
    sim::EmuOptions o;
    o.pushes = pushes;
    o.robot = robot;
    o.seed = seed;
    return o;
  }
  void sync_clock() { clock_.advance_to(Clock::time_point(std::chrono::microseconds(emulator_.now_us()))); }

  std::string robot_;
  std::mutex mutex_;  // the session's thread and EmulatorAccess callers (ground truth, stand-ups)
  sim::Emulator emulator_;
  SimClock clock_;
};

}  // namespace

std::unique_ptr<Transport> make_inprocess_transport(const std::string& robot, uint64_t seed,
                                                    EmulatorAccess** access, bool pushes) {
  auto t = std::make_unique<InProcessTransport>(robot, seed, pushes);
  if (access) *access = t.get();
  return t;
}

}  // namespace gaitlab::host
