#pragma once
// The ATmega2560 backend of node::Hal: USART0, Timer0 clock, Timer1 stepper ISR, TWI + ADXL345,
// LEDs. Only avr_board.cpp and avr_main.cpp touch registers; the logic they drive is host-tested.
#include <stdint.h>

#include "firmware/core/hal.hpp"
#include "firmware/mega/adxl345.hpp"
#include "firmware/mega/link_leds.hpp"
#include "firmware/mega/sensor_guard.hpp"
#include "firmware/mega/twi_master.hpp"

namespace gaitlab {
namespace mega {

// Ports, USART0 (250000 8N1), Timer0 (clock), Timer1 (4 kHz step tick), TWI (400 kHz). Call with
// interrupts disabled; sei() afterwards.
void board_init();

uint32_t board_micros();
// Step ISR runs so far (wraps); the main loop resets the watchdog only while it advances.
uint16_t board_step_ticks();
void board_write_leds(uint8_t bits);

class AvrTwiPort final : public TwiPort {
 public:
  void write_control(uint8_t twcr) override;
  uint8_t read_control() override;
  uint8_t read_status() override;
  void write_data(uint8_t twdr) override;
  uint8_t read_data() override;
  uint32_t micros() override { return board_micros(); }
};

class MegaHal final : public node::Hal {
 public:
  explicit MegaHal(Adxl345& accel) : accel_(accel), sensor_guard_(accel) {}

  size_t serial_read(uint8_t* buf, size_t cap) override;
  uint32_t micros() override { return board_micros(); }
  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override;
  bool joints_busy() override;
  void joints_read(int16_t* positions, uint8_t count) override;
  void joints_stop() override;
  GAITLAB_NODISCARD bool accel_read(int16_t raw[3]) override;
  uint16_t serial_overruns() override;
  bool apply_config(proto::ConfigKey key, int32_t value) override;
  void on_event(node::Event event, uint16_t detail) override;

  const LinkLeds& leds() const { return leds_; }
  SensorGuard& sensor_guard() { return sensor_guard_; }

 protected:
  size_t serial_tx_free() override;
  size_t serial_write(const uint8_t* data, size_t len) override;

 private:
  Adxl345& accel_;
  LinkLeds leds_;
  SensorGuard sensor_guard_;
};

}  // namespace mega
}  // namespace gaitlab
