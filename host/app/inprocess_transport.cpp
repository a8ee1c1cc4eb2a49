#include "host/app/inprocess_transport.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "sim/emu/emulator.hpp"

namespace gaitlab::host {

namespace {

class InProcessTransport final : public Transport, public EmulatorAccess {
 public:
  InProcessTransport(const std::string& robot, uint64_t seed)
      : robot_(robot), emulator_(make_options(robot, seed)), last_(Clock::now()) {}

  void write(const uint8_t* data, size_t len) override {
    {
      std::lock_guard lock(mutex_);
      emulator_.receive_from_host(data, len);
      host_wrote_ = true;
    }
    wake_.notify_all();
  }

  size_t read_some(uint8_t* buf, size_t cap, std::chrono::milliseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    std::unique_lock lock(mutex_);
    for (;;) {
      const auto now = Clock::now();
      // Lockstep: a command in flight runs to completion inside advance(); idle time follows the
      // wall clock so that heartbeats and the board's watchdog behave as on the real link.
      emulator_.advance(std::chrono::duration<double>(now - last_).count());
      last_ = now;
      host_wrote_ = false;
      const size_t n = emulator_.take_for_host(buf, cap);
      if (n > 0) return n;
      if (now >= deadline) return 0;
      // Idle: the node has nothing to say until the host writes or a millisecond of its clock passes.
      wake_.wait_until(lock, std::min(deadline, now + std::chrono::milliseconds(1)), [&] { return host_wrote_; });
    }
  }

  std::string describe() const override { return "emulator (in-process, " + robot_ + ")"; }

  void with(const std::function<void(sim::Emulator&)>& fn) override {
    std::lock_guard lock(mutex_);
    fn(emulator_);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static sim::EmuOptions make_options(const std::string& robot, uint64_t seed) {
    sim::EmuOptions o;
    o.robot = robot;
    o.seed = seed;
    return o;
  }

  std::string robot_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool host_wrote_ = false;
  sim::Emulator emulator_;
  Clock::time_point last_;
};

}  // namespace

std::unique_ptr<Transport> make_inprocess_transport(const std::string& robot, uint64_t seed,
                                                    EmulatorAccess** access) {
  auto t = std::make_unique<InProcessTransport>(robot, seed);
  if (access) *access = t.get();
  return t;
}

}  // namespace gaitlab::host
