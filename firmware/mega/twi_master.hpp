#pragma once
// Polled TWI (I2C) master: register write, register read and burst read with a timeout on every bus
// phase, so a dead bus (SDA/SCL stuck, no pull-ups) returns an error instead of hanging the loop.
// ATmega2560 datasheet §24 (TWI), status codes from Table 24-3 / 24-4 (util/twi.h names).
#include <stdint.h>

#include "common/compat.hpp"

namespace gaitlab {
namespace mega {

// TWCR bits (datasheet §24.9.2).
constexpr uint8_t kTwint = 1 << 7;
constexpr uint8_t kTwea = 1 << 6;
constexpr uint8_t kTwsta = 1 << 5;
constexpr uint8_t kTwsto = 1 << 4;
constexpr uint8_t kTwen = 1 << 2;

// TWSR status codes with the prescaler bits masked off.
constexpr uint8_t kTwStart = 0x08;
constexpr uint8_t kTwRepStart = 0x10;
constexpr uint8_t kTwMtSlaAck = 0x18;
constexpr uint8_t kTwMtSlaNack = 0x20;
constexpr uint8_t kTwMtDataAck = 0x28;
constexpr uint8_t kTwMtDataNack = 0x30;
constexpr uint8_t kTwMrSlaAck = 0x40;
constexpr uint8_t kTwMrSlaNack = 0x48;
constexpr uint8_t kTwMrDataAck = 0x50;
constexpr uint8_t kTwMrDataNack = 0x58;

enum class TwiResult : uint8_t {
  Ok = 0,
  AddressNack,  // no slave answered its address: missing or unpowered device
  DataNack,     // the slave refused a byte
  Timeout,      // TWINT never came: the bus is stuck or the peripheral is off
  BusError,     // an unexpected status (lost arbitration, bus error)
};

// The TWI registers as the state machine sees them; avr_twi.cpp maps them to TWCR/TWDR/TWSR,
// the host tests to a simulated bus and slave.
class TwiPort {
 public:
  virtual void write_control(uint8_t twcr) = 0;
  virtual uint8_t read_control() = 0;
  virtual uint8_t read_status() = 0;  // TWSR & 0xF8
  virtual void write_data(uint8_t twdr) = 0;
  virtual uint8_t read_data() = 0;
  virtual uint32_t micros() = 0;

 protected:
  ~TwiPort() = default;
};

// What a sensor driver needs from a bus; TwiMaster is the one implementation, tests may fake it.
class I2cBus {
 public:
  GAITLAB_NODISCARD virtual TwiResult write_reg(uint8_t address, uint8_t reg, uint8_t value) = 0;
  GAITLAB_NODISCARD virtual TwiResult read_regs(uint8_t address, uint8_t reg, uint8_t* buf,
                                                uint8_t count) = 0;

 protected:
  ~I2cBus() = default;
};

class TwiMaster final : public I2cBus {
 public:
  // One byte at 400 kHz takes 22.5 us; 1 ms per phase is generous yet bounds a dead bus.
  static constexpr uint32_t kPhaseTimeoutUs = 1000;

  explicit TwiMaster(TwiPort& port) : port_(port) {}

  // Enables the peripheral (the AVR glue sets the bit rate first: TWBR = 12, TWPS = 0 for 400 kHz).
  void begin();

  GAITLAB_NODISCARD TwiResult write_reg(uint8_t address, uint8_t reg, uint8_t value) override;
  GAITLAB_NODISCARD TwiResult read_regs(uint8_t address, uint8_t reg, uint8_t* buf,
                                        uint8_t count) override;

  // Transfers that failed, by any cause (saturates).
  uint16_t errors() const { return errors_; }

 private:
  bool wait();
  TwiResult start(uint8_t expected_status_a, uint8_t expected_status_b);
  TwiResult send(uint8_t byte, uint8_t ack_status, TwiResult nack_result, uint8_t nack_status,
                 uint8_t alt_ack_status = 0xFF);
  TwiResult send_sla_w(uint8_t address);
  void stop();
  TwiResult fail(TwiResult result);

  TwiPort& port_;
  uint16_t errors_ = 0;
};

}  // namespace mega
}  // namespace gaitlab
