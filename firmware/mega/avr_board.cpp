// Register-level glue for the ATmega2560 (datasheet section numbers in the comments). Everything
// with a decision in it lives in the host-tested classes; this file only moves bytes and bits.
#include "firmware/mega/avr_board.hpp"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "firmware/mega/board_pins.hpp"
#include "firmware/mega/clock.hpp"
#include "firmware/mega/serial_buffers.hpp"
#include "firmware/mega/stepper_bank.hpp"

namespace gaitlab {
namespace mega {

namespace {

SerialBuffers g_serial;
StepperBank g_steppers;
volatile uint32_t g_timer0_overflows = 0;
volatile uint16_t g_step_ticks = 0;

constexpr uint8_t kMaskA = StepperBank::coil_port_mask(Port::A);
constexpr uint8_t kMaskC = StepperBank::coil_port_mask(Port::C);
constexpr uint8_t kMaskL = StepperBank::coil_port_mask(Port::L);
static_assert(StepperBank::coil_port_mask(Port::B) == 0 && StepperBank::coil_port_mask(Port::D) == 0 &&
                  StepperBank::coil_port_mask(Port::E) == 0 && StepperBank::coil_port_mask(Port::G) == 0,
              "coils on a port the ISR does not write: extend write_coils()");
static_assert(kLedPort == Port::B, "the LEDs and the ISR probe are written to PORTB");

// 16 MHz / 8 / 4000 Hz = 500 counts per tick (Timer1 CTC, datasheet §17.9.2).
constexpr uint16_t kTimer1Ocr = F_CPU / 8 / StepperBank::kTickHz - 1;
static_assert(F_CPU / 8 % StepperBank::kTickHz == 0, "the step tick must divide the timer clock");
// U2X0 = 1: baud = F_CPU / (8 (UBRR + 1)); 16 MHz / 8 / 8 = 250000 exactly (datasheet §22.3.1).
constexpr uint16_t kUbrr = F_CPU / 8 / kBaud - 1;
static_assert(F_CPU / 8 % kBaud == 0, "250000 baud needs a 0 % error divisor");

inline void write_coils() {
  uint8_t v[kPortCount];
  g_steppers.port_values(v);
  PORTA = static_cast<uint8_t>((PORTA & ~kMaskA) | (v[static_cast<uint8_t>(Port::A)] & kMaskA));
  PORTC = static_cast<uint8_t>((PORTC & ~kMaskC) | (v[static_cast<uint8_t>(Port::C)] & kMaskC));
  PORTL = static_cast<uint8_t>((PORTL & ~kMaskL) | (v[static_cast<uint8_t>(Port::L)] & kMaskL));
}

}  // namespace

void board_init() {
  // Coil pins: outputs, low (ULN2003A off) before anything else so the motors never twitch.
  PORTA &= static_cast<uint8_t>(~kMaskA);
  PORTC &= static_cast<uint8_t>(~kMaskC);
  PORTL &= static_cast<uint8_t>(~kMaskL);
  DDRA |= kMaskA;
  DDRC |= kMaskC;
  DDRL |= kMaskL;
  const uint8_t led_bits = LinkLeds::led_mask() | (1 << kIsrProbeBit);
  PORTB &= static_cast<uint8_t>(~led_bits);
  DDRB |= led_bits;

  // USART0: 250000 baud with U2X, 8N1, RX complete interrupt (UDRE is enabled when there is data).
  // U2X0 before UBRR0: simavr computes its byte time when UBRR0L is written (order is free on silicon).
  UCSR0A = 1 << U2X0;
  UBRR0 = kUbrr;
  UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);
  UCSR0B = (1 << RXEN0) | (1 << TXEN0) | (1 << RXCIE0);

  // Timer0: normal mode, clk/64 = 4 us per count, overflow interrupt every 1.024 ms.
  TCCR0A = 0;
  TCCR0B = (1 << CS01) | (1 << CS00);
  TIMSK0 = 1 << TOIE0;

  // Timer1: CTC on OCR1A, clk/8, compare interrupt at the step tick.
  TCCR1A = 0;
  OCR1A = kTimer1Ocr;
  TCCR1B = (1 << WGM12) | (1 << CS11);
  TIMSK1 = 1 << OCIE1A;

  // TWI: SCL = F_CPU / (16 + 2 TWBR 4^TWPS) = 400 kHz with TWBR = 12, TWPS = 0 (datasheet §24.5.2).
  TWSR = 0;
  TWBR = 12;
}

uint32_t board_micros() {
  uint32_t overflows;
  uint8_t tcnt;
  bool pending;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    overflows = g_timer0_overflows;
    tcnt = TCNT0;
    pending = (TIFR0 & (1 << TOV0)) != 0;
  }
  return clock_micros(overflows, tcnt, pending);
}

uint16_t board_step_ticks() {
  uint16_t t;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = g_step_ticks; }
  return t;
}

void board_write_leds(uint8_t bits) {
  constexpr uint8_t mask = LinkLeds::led_mask();
  // The step ISR toggles PB4 in the same register: keep it out of this read-modify-write.
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    PORTB = static_cast<uint8_t>((PORTB & ~mask) | (bits & mask));
  }
}

// --- TWI --------------------------------------------------------------------------------------------

void AvrTwiPort::write_control(uint8_t twcr) { TWCR = twcr; }
uint8_t AvrTwiPort::read_control() { return TWCR; }
uint8_t AvrTwiPort::read_status() { return TWSR & 0xF8; }
void AvrTwiPort::write_data(uint8_t twdr) { TWDR = twdr; }
uint8_t AvrTwiPort::read_data() { return TWDR; }

// --- Hal ----------------------------------------------------------------------------------------------

size_t MegaHal::serial_read(uint8_t* buf, size_t cap) { return g_serial.read(buf, cap); }

size_t MegaHal::serial_tx_free() { return g_serial.tx_free(); }

size_t MegaHal::serial_write(const uint8_t* data, size_t len) {
  const size_t n = g_serial.write(data, len);
  if (n > 0) {
    // The UDRE ISR clears UDRIE0 in the same register when the ring runs dry.
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { UCSR0B |= 1 << UDRIE0; }
  }
  return n;
}

uint16_t MegaHal::serial_overruns() {
  uint16_t n;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { n = g_serial.overruns(); }
  return n;
}

void MegaHal::joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) {
  // Planning in float with every interrupt off held them off for ~13 400 cycles (0.84 ms = 21 byte
  // times at 250000 baud, measured under simavr for six joints with a duration): on silicon a frame
  // arriving meanwhile, an ESTOP included, overran the USART's 2-byte receive buffer, and the step
  // ISR stalled. So the arithmetic runs with interrupts on, from a snapshot of the positions, and
  // only the publication is atomic (~330 cycles). A joint that steps in
  // between is planned from a position a step or two old: its cruise speed is off by that fraction
  // of the distance, its target and reversal judged on the live position.
  int16_t from_hs[kJointCount];
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { g_steppers.snapshot_positions(from_hs); }
  const StepperBank::MovePlan plan = g_steppers.plan(targets, count, duration_ms, from_hs);
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { g_steppers.apply(plan); }
}

bool MegaHal::joints_busy() {
  bool busy;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { busy = g_steppers.busy(); }
  return busy;
}

void MegaHal::joints_read(int16_t* positions, uint8_t count) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { g_steppers.read(positions, count); }
}

void MegaHal::joints_stop() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_steppers.stop();
    // Release the coils now rather than at the next tick: this is the e-stop / link-loss path.
    write_coils();
  }
}

bool MegaHal::accel_read(int16_t raw[3]) { return accel_.read(raw); }

bool MegaHal::apply_config(proto::ConfigKey key, int32_t value) {
  bool ok = true;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    if (key == proto::ConfigKey::StepRateHz) ok = g_steppers.set_rate_limit(value);
    if (key == proto::ConfigKey::HoldCoils) g_steppers.set_hold(value != 0);
  }
  return ok;
}

void MegaHal::on_event(node::Event event, uint16_t detail) {
  (void)detail;
  leds_.on_event(event);
  sensor_guard_.on_event(event);
}

}  // namespace mega
}  // namespace gaitlab

// --- ISRs -----------------------------------------------------------------------------------------

ISR(USART0_RX_vect) {
  // UCSR0A first: reading UDR0 moves the FIFO on and clears DOR0 (datasheet §22.7.4).
  const uint8_t status = UCSR0A;
  const uint8_t data = UDR0;
  gaitlab::mega::g_serial.on_rx(status, data);
}

ISR(USART0_UDRE_vect) {
  uint8_t b;
  if (gaitlab::mega::g_serial.next_tx(b)) {
    UDR0 = b;
  } else {
    UCSR0B &= static_cast<uint8_t>(~(1 << UDRIE0));
  }
}

ISR(TIMER0_OVF_vect) { gaitlab::mega::g_timer0_overflows = gaitlab::mega::g_timer0_overflows + 1; }

ISR(TIMER1_COMPA_vect) {
  PORTB |= 1 << gaitlab::mega::kIsrProbeBit;
  // Six ramping joints take up to ~2600 cycles, longer than the USART's two-byte FIFO covers at
  // 250000 baud (640 cycles a byte): mask only this interrupt and let the UART ISRs nest, so a
  // step tick never costs an RX overrun. Nothing the UART ISRs touch is touched here.
  TIMSK1 &= static_cast<uint8_t>(~(1 << OCIE1A));
  sei();
  if (gaitlab::mega::g_steppers.tick()) gaitlab::mega::write_coils();
  gaitlab::mega::g_step_ticks = static_cast<uint16_t>(gaitlab::mega::g_step_ticks + 1);
  cli();
  TIMSK1 |= 1 << OCIE1A;
  PORTB &= static_cast<uint8_t>(~(1 << gaitlab::mega::kIsrProbeBit));
}
