#pragma once
// Consistent Overhead Byte Stuffing (Cheshire & Baker 1999): removes every 0x00 from a frame so that
// 0x00 can delimit frames on the wire and a receiver resynchronises at the next delimiter.
#include "common/compat.hpp"

namespace gaitlab {
namespace proto {

// Worst-case encoded size of `len` bytes (one overhead byte per 254, plus the leading code byte).
constexpr size_t cobs_max_encoded(size_t len) { return len + len / 254 + 1; }

// Encodes `len` bytes into `out` (without the trailing delimiter). Returns the encoded length, or 0
// when `cap` is too small.
GAITLAB_NODISCARD size_t cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap);

// Decodes `len` stuffed bytes (no delimiter) into `out`. Returns the decoded length, or -1 when the
// input is not valid COBS (a zero byte, or a code that runs past the end) or does not fit in `cap`.
GAITLAB_NODISCARD int cobs_decode(const uint8_t* in, size_t len, uint8_t* out, size_t cap);

}  // namespace proto
}  // namespace gaitlab
