#pragma once
// Fixed-capacity byte ring for one producer and one consumer on different contexts (an ISR and the
// main loop). Free-running 8-bit head/tail counters: each side writes only its own counter, and an
// 8-bit store is atomic on the AVR, so neither side needs to block interrupts.
#include <stddef.h>
#include <stdint.h>

namespace gaitlab {
namespace mega {

// Stops the compiler from moving the data store past the index store that publishes it (both
// contexts run on one core, so a compiler barrier is all the ordering we need).
inline void compiler_barrier() { __asm__ __volatile__("" ::: "memory"); }

template <uint8_t Capacity>
class RingBuffer {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  // 8-bit counters distinguish full from empty only while the count fits in 0..Capacity < 256.
  static_assert(Capacity <= 128, "capacity must be at most 128 with 8-bit counters");

 public:
  static constexpr uint8_t kCapacity = Capacity;

  // Producer side. A full ring refuses the byte (counted) rather than overwrite unread data.
  bool push(uint8_t byte) {
    const uint8_t head = head_;
    if (static_cast<uint8_t>(head - tail_) >= Capacity) {
      if (overflows_ != 0xFFFF) overflows_ = static_cast<uint16_t>(overflows_ + 1);
      return false;
    }
    data_[head & (Capacity - 1)] = byte;
    compiler_barrier();
    head_ = static_cast<uint8_t>(head + 1);
    return true;
  }

  // Consumer side.
  bool pop(uint8_t& byte) {
    const uint8_t tail = tail_;
    if (tail == head_) return false;
    byte = data_[tail & (Capacity - 1)];
    compiler_barrier();
    tail_ = static_cast<uint8_t>(tail + 1);
    return true;
  }

  uint8_t size() const { return static_cast<uint8_t>(head_ - tail_); }
  uint8_t free_space() const { return static_cast<uint8_t>(Capacity - size()); }
  bool empty() const { return head_ == tail_; }
  // Bytes refused because the ring was full (saturates).
  uint16_t overflows() const { return overflows_; }

 private:
  volatile uint8_t head_ = 0;
  volatile uint8_t tail_ = 0;
  volatile uint16_t overflows_ = 0;
  uint8_t data_[Capacity] = {};
};

}  // namespace mega
}  // namespace gaitlab
