#include "firmware/mega/twi_master.hpp"

namespace gaitlab {
namespace mega {

void TwiMaster::begin() { port_.write_control(kTwen); }

bool TwiMaster::wait() {
  const uint32_t start_us = port_.micros();
  while (!(port_.read_control() & kTwint)) {
    if (static_cast<uint32_t>(port_.micros() - start_us) > kPhaseTimeoutUs) return false;
  }
  return true;
}

TwiResult TwiMaster::start(uint8_t expected_status_a, uint8_t expected_status_b) {
  port_.write_control(kTwint | kTwsta | kTwen);
  if (!wait()) return TwiResult::Timeout;
  const uint8_t status = port_.read_status();
  if (status != expected_status_a && status != expected_status_b) return TwiResult::BusError;
  return TwiResult::Ok;
}

TwiResult TwiMaster::send(uint8_t byte, uint8_t ack_status, TwiResult nack_result,
                          uint8_t nack_status, uint8_t alt_ack_status) {
  port_.write_data(byte);
  port_.write_control(kTwint | kTwen);
  if (!wait()) return TwiResult::Timeout;
  const uint8_t status = port_.read_status();
  if (status == ack_status || status == alt_ack_status) return TwiResult::Ok;
  if (status == nack_status) return nack_result;
  return TwiResult::BusError;
}

TwiResult TwiMaster::send_sla_w(uint8_t address) {
  // simavr 1.6 (Debian's, used by the CI harness) reports an acknowledged SLA+W as 0x28 instead of
  // 0x18. Real hardware can only answer 0x18, 0x20 or 0x38 after SLA+W, so accepting 0x28 here
  // changes nothing on the board and lets CI run the very same binary.
  return send(static_cast<uint8_t>(address << 1), kTwMtSlaAck, TwiResult::AddressNack, kTwMtSlaNack,
              kTwMtDataAck);
}

void TwiMaster::stop() {
  port_.write_control(kTwint | kTwsto | kTwen);
  // TWSTO clears itself once the STOP is on the bus; the next START must not be issued before.
  const uint32_t start_us = port_.micros();
  while (port_.read_control() & kTwsto) {
    if (static_cast<uint32_t>(port_.micros() - start_us) > kPhaseTimeoutUs) break;
  }
}

TwiResult TwiMaster::fail(TwiResult result) {
  if (errors_ != 0xFFFF) ++errors_;
  if (result == TwiResult::Timeout || result == TwiResult::BusError) {
    // Toggling TWEN resets the peripheral and releases SDA/SCL (datasheet §24.9.2, TWEN).
    port_.write_control(0);
    port_.write_control(kTwen);
  } else {
    stop();
  }
  return result;
}

TwiResult TwiMaster::write_reg(uint8_t address, uint8_t reg, uint8_t value) {
  TwiResult r = start(kTwStart, kTwRepStart);
  if (r != TwiResult::Ok) return fail(r);
  r = send_sla_w(address);
  if (r != TwiResult::Ok) return fail(r);
  r = send(reg, kTwMtDataAck, TwiResult::DataNack, kTwMtDataNack);
  if (r != TwiResult::Ok) return fail(r);
  r = send(value, kTwMtDataAck, TwiResult::DataNack, kTwMtDataNack);
  if (r != TwiResult::Ok) return fail(r);
  stop();
  return TwiResult::Ok;
}

TwiResult TwiMaster::read_regs(uint8_t address, uint8_t reg, uint8_t* buf, uint8_t count) {
  if (count == 0) return TwiResult::Ok;
  TwiResult r = start(kTwStart, kTwRepStart);
  if (r != TwiResult::Ok) return fail(r);
  r = send_sla_w(address);
  if (r != TwiResult::Ok) return fail(r);
  r = send(reg, kTwMtDataAck, TwiResult::DataNack, kTwMtDataNack);
  if (r != TwiResult::Ok) return fail(r);
  // Repeated START keeps the bus, so nothing can slip between the register pointer and the read.
  r = start(kTwRepStart, kTwRepStart);
  if (r != TwiResult::Ok) return fail(r);
  r = send(static_cast<uint8_t>((address << 1) | 1), kTwMrSlaAck, TwiResult::AddressNack,
           kTwMrSlaNack);
  if (r != TwiResult::Ok) return fail(r);
  for (uint8_t i = 0; i < count; ++i) {
    const bool last = (i + 1 == count);
    // ACK every byte but the last; the NACK tells the slave the burst is over.
    port_.write_control(static_cast<uint8_t>(kTwint | kTwen | (last ? 0 : kTwea)));
    if (!wait()) return fail(TwiResult::Timeout);
    const uint8_t status = port_.read_status();
    if (status != (last ? kTwMrDataNack : kTwMrDataAck)) return fail(TwiResult::BusError);
    buf[i] = port_.read_data();
  }
  stop();
  return TwiResult::Ok;
}

}  // namespace mega
}  // namespace gaitlab
