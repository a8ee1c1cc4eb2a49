#include "sim/avr/uart_line.hpp"

extern "C" {
#include <simavr/sim_interrupts.h>
#include <simavr/sim_io.h>
#include <simavr/sim_regbit.h>
}

#include <cstring>
#include <stdexcept>
#include <string>

namespace gaitlab::sim {
namespace {

constexpr uint8_t kUcsrcParityMask = 0x30;  // UPMn1:0 (datasheet §22.10.4); 0 = no parity

}  // namespace

UartRxLine::UartRxLine(avr_t* avr, char uart_name)
    : avr_(avr), cycles_per_byte_(static_cast<uint64_t>(avr->frequency) * kBitsPerFrame / kLineBaud) {
  for (avr_io_t* port = avr->io_port; port != nullptr; port = port->next) {
    if (std::strcmp(port->kind, "uart") == 0 && reinterpret_cast<avr_uart_t*>(port)->name == uart_name) {
      uart_ = reinterpret_cast<avr_uart_t*>(port);
    }
  }
  if (uart_ == nullptr) throw std::runtime_error(std::string("simavr's core has no UART ") + uart_name);
  auto& udr = avr->io[AVR_DATA_TO_IO(uart_->r_udr)];
  udr.r.c = udr_read;
  udr.r.param = this;
  auto& ubrrl = avr->io[AVR_DATA_TO_IO(uart_->ubrrl.reg)];
  simavr_ubrr_write_ = ubrrl.w.c;
  simavr_ubrr_param_ = ubrrl.w.param;
  ubrrl.w.c = ubrr_write;
  ubrrl.w.param = this;
}

void UartRxLine::send(const uint8_t* data, size_t len) {
  wire_.insert(wire_.end(), data, data + len);
  if (!timer_armed_ && !wire_.empty()) arm();
}

void UartRxLine::arm() {
  timer_armed_ = true;
  start_next(avr_->cycle);
  avr_cycle_timer_register(avr_, cycles_per_byte_, frame_done, this);
}

void UartRxLine::on_reset() {
  flush();
  lost_since_ = false;
  timer_armed_ = false;  // avr_reset cancelled it; the byte on the wire restarts from here
  if (!wire_.empty()) arm();
}

avr_cycle_count_t UartRxLine::frame_done(avr_t*, avr_cycle_count_t when, void* param) {
  auto* self = static_cast<UartRxLine*>(param);
  const uint8_t byte = self->wire_.front();
  self->wire_.pop_front();
  self->complete(byte, when);
  if (self->wire_.empty()) {
    self->timer_armed_ = false;
    return 0;
  }
  self->start_next(when);
  return when + self->cycles_per_byte_;
}

// A start bit: a frame still waiting in the shift register is overwritten.
void UartRxLine::start_next(uint64_t) {
  if (!shift_full_) return;
  shift_full_ = false;
  lost_since_ = true;
  ++lost_overrun_;
}

void UartRxLine::complete(uint8_t byte, uint64_t when) {
  if (!avr_regbit_get(avr_, uart_->rxen)) {
    // A disabled receiver ignores the line and its FIFO is flushed (datasheet §22.7.4).
    flush();
    ++lost_disabled_;
    return;
  }
  if (count_ < 2) {
    push(byte, when);
  } else {
    shift_full_ = true;
    shift_byte_ = byte;
  }
}

void UartRxLine::push(uint8_t byte, uint64_t when) {
  fifo_[count_++] = Entry{byte, lost_since_};
  lost_since_ = false;
  ++delivered_;
  if (count_ == 1) show_head();
  avr_raise_interrupt(avr_, &uart_->rxc);
  if (tap_) tap_(byte, when);
}

uint8_t UartRxLine::pop() {
  const uint8_t v = fifo_[0].byte;
  fifo_[0] = fifo_[1];
  --count_;
  if (shift_full_) {
    shift_full_ = false;
    push(shift_byte_, avr_->cycle);
  }
  show_head();
  if (count_ == 0) {
    // RXC0 is sticky in simavr (cleared by software, not by the vector): clear flag and pending.
    avr_clear_interrupt(avr_, &uart_->rxc);
    avr_regbit_clear(avr_, uart_->rxc.raised);
  } else {
    // RXC0 is a level on silicon: the interrupt stays requested while the FIFO holds a byte, but
    // simavr drops the request when it enters the vector.
    avr_raise_interrupt(avr_, &uart_->rxc);
  }
  return v;
}

// UCSR0A's error flags belong to the frame at the head of the FIFO.
void UartRxLine::show_head() { avr_regbit_setto(avr_, uart_->dor, count_ > 0 && fifo_[0].dor ? 1 : 0); }

void UartRxLine::flush() {
  count_ = 0;
  shift_full_ = false;
  show_head();
  avr_clear_interrupt(avr_, &uart_->rxc);
  avr_regbit_clear(avr_, uart_->rxc.raised);
}

uint8_t UartRxLine::udr_read(avr_t* avr, avr_io_addr_t addr, void* param) {
  auto* self = static_cast<UartRxLine*>(param);
  // Reading an empty UDR0 returns the last byte again; nothing moves.
  if (self->count_ == 0) return avr->data[addr];
  return self->pop();
}

void UartRxLine::ubrr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* param) {
  auto* self = static_cast<UartRxLine*>(param);
  self->simavr_ubrr_write_(avr, addr, v, self->simavr_ubrr_param_);
  avr_uart_t* u = self->uart_;
  const uint32_t ubrr = avr_regbit_get(avr, u->ubrrl) | (static_cast<uint32_t>(avr_regbit_get(avr, u->ubrrh)) << 8);
  const uint64_t cycles_per_bit = static_cast<uint64_t>(ubrr + 1) * (avr_regbit_get(avr, u->u2x) ? 8 : 16);
  static constexpr int kDataBits[] = {5, 6, 7, 8, 8, 8, 8, 9};  // UCSZn2:0 (datasheet table 22-11)
  const int data_bits = kDataBits[avr_regbit_get(avr, u->ucsz) | (avr_regbit_get(avr, u->ucsz2) << 2)];
  const int parity_bits = (avr->data[u->r_ucsrc] & kUcsrcParityMask) != 0 ? 1 : 0;
  const int stop_bits = 1 + avr_regbit_get(avr, u->usbs);
  u->cycles_per_byte = cycles_per_bit * static_cast<uint64_t>(1 + data_bits + parity_bits + stop_bits);
}

}  // namespace gaitlab::sim
