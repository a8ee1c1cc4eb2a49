#pragma once
// USART0's receiver as the silicon has it, in front of simavr's (private to sim/avr: simavr types).
//
// simavr 1.6 keeps 64 received bytes in a FIFO and asks the sender to pace itself with XON/XOFF, so
// a firmware that leaves its RX interrupt blocked for 20 byte times loses nothing under simavr and
// overruns on the board. The ATmega2560 (datasheet §22.7) has a two-byte receive FIFO plus the
// shift register: a frame that has fully arrived waits in the shift register while the FIFO is
// full, and is lost when the next start bit comes; DOR0 (UCSR0A bit 3) then goes with the next
// frame that reaches the FIFO ("one or more frames lost between the frame last read and the next").
//
// This class models exactly that, without patching simavr: the host's bytes go on a wire at the
// host's line rate (one per 640 cycles: 10 bits at 250000 baud, 16 MHz) from a cycle timer, into
// its own two-entry FIFO; it takes over UDR0's read handler (simavr's FIFO is never fed) and
// drives simavr's RXC vector and the DOR0 bit. Transmission stays simavr's, with its byte time
// corrected (simavr 1.6 counts a parity bit that 8N1 does not have: 704 cycles, not 640).
extern "C" {
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
}

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>

namespace gaitlab::sim {

class UartRxLine {
 public:
  static constexpr uint32_t kLineBaud = 250000;
  static constexpr uint32_t kBitsPerFrame = 10;  // start, 8 data, stop (8N1)

  // `uart_name` is simavr's: '0' for USART0. Throws std::runtime_error if the core has no such UART.
  UartRxLine(avr_t* avr, char uart_name);

  // Host bytes onto the wire, back to back after whatever is still on it.
  void send(const uint8_t* data, size_t len);
  // After avr_reset: simavr cancelled every cycle timer and cleared the registers (RXEN is off).
  void on_reset();

  size_t backlog() const { return wire_.size(); }  // bytes not yet on the wire
  uint64_t cycles_per_byte() const { return cycles_per_byte_; }
  uint64_t delivered() const { return delivered_; }        // reached the FIFO
  uint64_t lost_overrun() const { return lost_overrun_; }  // lost as on silicon: DOR0
  uint64_t lost_disabled() const { return lost_disabled_; }  // arrived while RXEN0 was off
  // Called with each byte as it reaches the FIFO, and the cycle it does.
  void set_tap(std::function<void(uint8_t, uint64_t)> tap) { tap_ = std::move(tap); }

 private:
  struct Entry {
    uint8_t byte;
    bool dor;
  };
  static avr_cycle_count_t frame_done(avr_t* avr, avr_cycle_count_t when, void* param);
  static uint8_t udr_read(avr_t* avr, avr_io_addr_t addr, void* param);
  static void ubrr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* param);
  void complete(uint8_t byte, uint64_t when);
  void start_next(uint64_t when);
  void push(uint8_t byte, uint64_t when);
  uint8_t pop();
  void show_head();
  void flush();
  void arm();

  avr_t* avr_;
  avr_uart_t* uart_ = nullptr;
  avr_io_write_t simavr_ubrr_write_ = nullptr;
  void* simavr_ubrr_param_ = nullptr;
  uint64_t cycles_per_byte_;
  std::deque<uint8_t> wire_;
  bool timer_armed_ = false;
  Entry fifo_[2] = {};
  uint8_t count_ = 0;
  bool shift_full_ = false;  // a complete frame waits in the shift register (the FIFO is full)
  uint8_t shift_byte_ = 0;
  bool lost_since_ = false;  // DOR0 for the next frame that reaches the FIFO
  uint64_t delivered_ = 0;
  uint64_t lost_overrun_ = 0;
  uint64_t lost_disabled_ = 0;
  std::function<void(uint8_t, uint64_t)> tap_;
};

}  // namespace gaitlab::sim
