#pragma once
// Arduino Mega 2560 wiring of the seed-002 biped: the one pin map, used by the firmware and by the
// simavr harness that decodes the coil pins (README "Wiring" repeats it for the soldering iron).
// ATmega2560 datasheet §13 (I/O ports); Arduino pin numbers from the Mega 2560 Rev3 schematic.
#include <stdint.h>

namespace gaitlab {
namespace mega {

// The AVR I/O ports by letter; the firmware maps them to registers, the harness to simavr IRQs.
enum class Port : uint8_t { A, B, C, D, E, G, L };

struct CoilPins {
  Port port;
  uint8_t first_bit;  // IN1..IN4 of the ULN2003A on bits first_bit .. first_bit+3
};

// Joint order is the protocol's: L hip, L knee, L ankle, R hip, R knee, R ankle.
//   L hip   PA0..PA3  (D22..D25)      L knee  PA4..PA7 (D26..D29)
//   L ankle PC0..PC3  (D37..D34)      R hip   PC4..PC7 (D33..D30)
//   R knee  PL0..PL3  (D49..D46)      R ankle PL4..PL7 (D45..D42)
constexpr uint8_t kJointCount = 6;
constexpr CoilPins kCoilPins[kJointCount] = {
    {Port::A, 0}, {Port::A, 4}, {Port::C, 0}, {Port::C, 4}, {Port::L, 0}, {Port::L, 4},
};

// 28BYJ-48 half-step sequence on IN1..IN4 (bit 0 = IN1): 1000 1100 0100 0110 0010 0011 0001 1001.
// Walking it forwards turns the output shaft one way, backwards the other.
constexpr uint8_t kHalfStepSequence[8] = {0x1, 0x3, 0x2, 0x6, 0x4, 0xC, 0x8, 0x9};

// LEDs (active high): link state for whoever stands next to the robot.
constexpr Port kLedPort = Port::B;
constexpr uint8_t kLedHeartbeatBit = 7;  // D13, the on-board "L" LED: blinks while the loop runs
constexpr uint8_t kLedSessionBit = 6;    // D12: a host session is up
constexpr uint8_t kLedFaultBit = 5;      // D11: fault, e-stop or link timeout
// D10 (PB4) is high while the stepper ISR runs, so a scope (or the simavr harness) can measure it.
constexpr uint8_t kIsrProbeBit = 4;

// ADXL345 on TWI: SDA = D20 (PD1), SCL = D21 (PD0); 7-bit address 0x53 (SDO/ALT low).
constexpr uint8_t kAdxl345Address = 0x53;

// USART0 (D0/D1) goes to the ATmega16U2 USB bridge.
constexpr uint32_t kBaud = 250000;

}  // namespace mega
}  // namespace gaitlab
