#pragma once
// The TWI peripheral plus one slave with a register file and an auto-incrementing register pointer
// (the ADXL345's multi-byte protocol), for the host tests of the TWI master and the drivers above it.
#include <cstdint>
#include <utility>
#include <vector>

#include "firmware/mega/board_pins.hpp"
#include "firmware/mega/twi_master.hpp"

namespace gaitlab::mega::test {

// TWINT comes back at once unless the bus is dead.
class FakeTwi final : public gaitlab::mega::TwiPort {
 public:
  bool slave_present = true;
  bool dead_bus = false;
  bool simavr16_sla_w_status = false;  // report an acked SLA+W as 0x28, as simavr 1.6 does
  uint8_t slave_address = gaitlab::mega::kAdxl345Address;
  uint8_t regs[64] = {};
  std::vector<std::pair<uint8_t, uint8_t>> writes;  // (register, value)
  int stops = 0;
  int resets = 0;
  int starts = 0;
  uint32_t now_us = 0;

  void write_control(uint8_t v) override {
    if (!(v & gaitlab::mega::kTwen)) {
      ++resets;
      started_ = false;
      control_ = 0;
      return;
    }
    if (v & gaitlab::mega::kTwsto) {
      ++stops;
      started_ = false;
      control_ = gaitlab::mega::kTwen;  // TWSTO clears at once; TWINT is not set by a STOP
      return;
    }
    control_ = gaitlab::mega::kTwen;
    if (dead_bus) return;
    if (v & gaitlab::mega::kTwsta) {
      ++starts;
      status_ = started_ ? gaitlab::mega::kTwRepStart : gaitlab::mega::kTwStart;
      started_ = true;
      expect_address_ = true;
    } else if (!started_) {
      status_ = 0x00;  // bus error: data without a START
    } else if (expect_address_) {
      expect_address_ = false;
      reading_ = data_ & 1;
      selected_ = slave_present && (data_ >> 1) == slave_address;
      first_write_ = true;
      if (reading_) status_ = selected_ ? gaitlab::mega::kTwMrSlaAck : gaitlab::mega::kTwMrSlaNack;
      else if (selected_) status_ = simavr16_sla_w_status ? gaitlab::mega::kTwMtDataAck : gaitlab::mega::kTwMtSlaAck;
      else status_ = gaitlab::mega::kTwMtSlaNack;
    } else if (!reading_) {
      if (first_write_) {
        pointer_ = data_;
        first_write_ = false;
      } else {
        writes.emplace_back(pointer_, data_);
        regs[pointer_ & 63] = data_;
        ++pointer_;
      }
      status_ = gaitlab::mega::kTwMtDataAck;
    } else {
      data_ = regs[pointer_ & 63];
      ++pointer_;
      status_ = (v & gaitlab::mega::kTwea) ? gaitlab::mega::kTwMrDataAck : gaitlab::mega::kTwMrDataNack;
    }
    control_ |= gaitlab::mega::kTwint;
  }
  uint8_t read_control() override { return control_; }
  uint8_t read_status() override { return status_; }
  void write_data(uint8_t v) override { data_ = v; }
  uint8_t read_data() override { return data_; }
  uint32_t micros() override { return now_us += 3; }

 private:
  uint8_t control_ = 0;
  uint8_t status_ = 0xF8;
  uint8_t data_ = 0;
  uint8_t pointer_ = 0;
  bool started_ = false;
  bool expect_address_ = false;
  bool reading_ = false;
  bool selected_ = false;
  bool first_write_ = false;
};

}  // namespace gaitlab::mega::test
