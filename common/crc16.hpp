#pragma once
// CRC-16/MCRF4XX: poly 0x1021 reflected (0x8408), init 0xFFFF, no final xor. This is avr-libc's
// _crc_ccitt_update (util/crc16.h); check value over "123456789" is 0x6F91.
#include "common/compat.hpp"

namespace gaitlab {
namespace proto {

constexpr uint16_t kCrcInit = 0xFFFF;

// Bitwise on purpose: a 512-byte table does not belong in the Mega's 8 KiB of SRAM, and the update
// costs a few cycles per bit, well below one UART byte time at 250000 baud (40 µs).
constexpr uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  crc = static_cast<uint16_t>(crc ^ byte);
  for (uint8_t bit = 0; bit < 8; ++bit) {
    crc = (crc & 1u) ? static_cast<uint16_t>((crc >> 1) ^ 0x8408u) : static_cast<uint16_t>(crc >> 1);
  }
  return crc;
}

constexpr uint16_t crc16(const uint8_t* data, size_t len, uint16_t crc = kCrcInit) {
  for (size_t i = 0; i < len; ++i) crc = crc16_update(crc, data[i]);
  return crc;
}

}  // namespace proto
}  // namespace gaitlab
