#include "common/cobs.hpp"

namespace gaitlab {
namespace proto {

size_t cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap) {
  if (cap < cobs_max_encoded(len)) return 0;
  size_t code_at = 0;
  size_t write = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < len; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = write++;
      code = 1;
      continue;
    }
    out[write++] = in[i];
    if (++code == 0xFF) {
      out[code_at] = code;
      code_at = write++;
      code = 1;
    }
  }
  out[code_at] = code;
  return write;
}

int cobs_decode(const uint8_t* in, size_t len, uint8_t* out, size_t cap) {
  size_t read = 0;
  size_t write = 0;
  while (read < len) {
    const uint8_t code = in[read++];
    if (code == 0) return -1;
    const size_t run = static_cast<size_t>(code - 1);
    if (read + run > len || write + run > cap) return -1;
    for (size_t i = 0; i < run; ++i) {
      const uint8_t b = in[read++];
      if (b == 0) return -1;
      out[write++] = b;
    }
    // A block shorter than 255 stands for a zero, except at the very end of the frame.
    if (code != 0xFF && read < len) {
      if (write >= cap) return -1;
      out[write++] = 0;
    }
  }
  return static_cast<int>(write);
}

}  // namespace proto
}  // namespace gaitlab
