#pragma once
// micros() from Timer0: prescaler 64 at 16 MHz = 4 us per count, 256 counts per overflow (1.024 ms).
// The arithmetic lives here so the host tests check the wrap and the pending-overflow case.
#include <stdint.h>

namespace gaitlab {
namespace mega {

constexpr uint8_t kClockUsPerTick = 4;

// `overflows` is the ISR's count, `tcnt` is TCNT0 and `overflow_pending` is TOV0, all read with
// interrupts blocked. A pending TOV0 with a small TCNT0 means the counter wrapped after interrupts
// were blocked and the ISR has not counted it yet; a large TCNT0 means it was read before the wrap.
inline uint32_t clock_micros(uint32_t overflows, uint8_t tcnt, bool overflow_pending) {
  if (overflow_pending && tcnt < 255) ++overflows;
  // Computed modulo 2^32 throughout, so micros() wraps exactly at 2^32 like the Hal promises.
  const uint32_t ticks = (overflows << 8) + tcnt;
  return ticks * kClockUsPerTick;
}

}  // namespace mega
}  // namespace gaitlab
