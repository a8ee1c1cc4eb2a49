#pragma once
// The USART's software side: RX and TX rings and the overrun count, independent of the registers so
// the host tests drive it as the ISRs would. avr_usart.cpp feeds it from USART0's ISRs.
#include <stddef.h>
#include <stdint.h>

#include "firmware/mega/ring_buffer.hpp"

namespace gaitlab {
namespace mega {

// UCSR0A bits the RX ISR looks at (ATmega2560 datasheet §22.10.2).
constexpr uint8_t kUcsraDataOverrun = 1 << 3;  // DOR0: a byte arrived while UDR0's FIFO was full
constexpr uint8_t kUcsraFrameError = 1 << 4;   // FE0

class SerialBuffers {
 public:
  static constexpr uint8_t kRxCapacity = 128;
  static constexpr uint8_t kTxCapacity = 128;

  // RX complete ISR: `ucsra` read before `udr` (the datasheet's order: reading UDR0 clears the flags).
  // A hardware overrun and a full ring both lose bytes; both are counted, never silently dropped.
  void on_rx(uint8_t ucsra, uint8_t udr) {
    if (ucsra & kUcsraDataOverrun) bump_overruns();
    if (!rx_.push(udr)) bump_overruns();
  }

  // UDRE ISR: the next byte to send, or false when the TX ring is drained (the ISR then disables
  // itself until serial_write queues more).
  bool next_tx(uint8_t& byte) { return tx_.pop(byte); }

  // Main loop side.
  size_t read(uint8_t* buf, size_t cap) {
    size_t n = 0;
    while (n < cap && rx_.pop(buf[n])) ++n;
    return n;
  }
  size_t write(const uint8_t* data, size_t len) {
    size_t n = 0;
    while (n < len && tx_.push(data[n])) ++n;
    return n;
  }
  bool tx_pending() const { return !tx_.empty(); }
  // One byte each: the UDRE ISR moving the tail cannot tear the read, only make the room larger.
  size_t tx_free() const { return tx_.free_space(); }

  // 16-bit: the AVR glue reads it with interrupts blocked.
  uint16_t overruns() const { return overruns_; }

 private:
  void bump_overruns() {
    if (overruns_ != 0xFFFF) overruns_ = static_cast<uint16_t>(overruns_ + 1);
  }

  RingBuffer<kRxCapacity> rx_;
  RingBuffer<kTxCapacity> tx_;
  volatile uint16_t overruns_ = 0;
};

}  // namespace mega
}  // namespace gaitlab
