#pragma once
// Small helpers shared by the protocol tests: feeding bytes to a receiver, building frames by hand.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/frame.hpp"

namespace gaitlab::proto::test {

using Bytes = std::vector<uint8_t>;

// Pushes every byte and returns a copy of each frame the receiver delivered, in order.
inline std::vector<Frame> feed(FrameReceiver& rx, const Bytes& bytes) {
  std::vector<Frame> got;
  for (uint8_t b : bytes) {
    if (rx.push(b)) got.push_back(rx.frame());
  }
  return got;
}

template <typename T>
Bytes wire(const T& msg, uint8_t seq) {
  Bytes out(kMaxWireFrame);
  out.resize(encode_frame(msg, seq, out.data(), out.size()));
  return out;
}

// Stuffs an arbitrary decoded frame (header, payload, CRC exactly as given) and appends the delimiter,
// so tests can put on the wire what no conforming encoder would.
inline Bytes stuff(const Bytes& decoded) {
  Bytes out(cobs_max_encoded(decoded.size()) + 1);
  const size_t n = cobs_encode(decoded.data(), decoded.size(), out.data(), out.size());
  out.resize(n);
  out.push_back(kDelimiter);
  return out;
}

// Header + payload + the CRC seeded with `seed_type`'s seed (normally the frame's own type).
inline Bytes raw_frame(uint8_t version, uint8_t type, uint8_t seq, uint8_t len, const Bytes& payload,
                       uint8_t seed) {
  Bytes f{version, type, seq, 0, len};
  f.insert(f.end(), payload.begin(), payload.end());
  const uint16_t crc = crc16(f.data(), f.size(), crc16_update(kCrcInit, seed));
  f.push_back(static_cast<uint8_t>(crc));
  f.push_back(static_cast<uint8_t>(crc >> 8));
  return f;
}

inline bool same_frame(const Frame& a, const Frame& b) {
  if (a.header.version != b.header.version || a.header.type != b.header.type ||
      a.header.seq != b.header.seq || a.header.flags != b.header.flags ||
      a.header.len != b.header.len) {
    return false;
  }
  for (size_t i = 0; i < a.header.len; ++i) {
    if (a.payload[i] != b.payload[i]) return false;
  }
  return true;
}

}  // namespace gaitlab::proto::test
