#pragma once
// The emulated SSC-32 behind a pi::ByteLink, in memory: what brat-node's Ssc32Driver writes goes
// straight into the controller, and its replies are queued for the driver to read. The emulator
// answers synchronously, so a read never has to wait for bytes still on their way: whatever is not
// queued by the time read() runs will never come, and the deadlines (wall-clock) are never needed.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "firmware/pi/byte_link.hpp"
#include "sim/devices/ssc32_emulator.hpp"

namespace gaitlab::sim {

class Ssc32MemoryLink final : public pi::ByteLink {
 public:
  explicit Ssc32MemoryLink(Ssc32Emulator& ssc) : ssc_(ssc) {}

  bool write_all(const uint8_t* data, size_t len, pi::SteadyClock::time_point) override {
    ssc_.receive(data, len);
    const std::vector<uint8_t> out = ssc_.take_output();
    pending_.insert(pending_.end(), out.begin(), out.end());
    return true;
  }
  size_t read(uint8_t* out, size_t n, pi::SteadyClock::time_point) override {
    size_t i = 0;
    for (; i < n && !pending_.empty(); ++i) {
      out[i] = pending_.front();
      pending_.pop_front();
    }
    return i;
  }
  void discard_input() override { pending_.clear(); }

 private:
  Ssc32Emulator& ssc_;
  std::deque<uint8_t> pending_;
};

}  // namespace gaitlab::sim
