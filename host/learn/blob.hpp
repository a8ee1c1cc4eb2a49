#pragma once
// Large float arrays (replay buffer, optimiser moments) go into checkpoints as base64 of their bytes:
// exact round trip and about a quarter of the size of JSON numbers.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

inline std::string bytes_to_base64(const void* data, size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const uint8_t*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const uint32_t v = (uint32_t{p[i]} << 16) | (uint32_t{p[i + 1]} << 8) | p[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < size) {
    uint32_t v = uint32_t{p[i]} << 16;
    if (i + 1 < size) v |= uint32_t{p[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += (i + 1 < size) ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// `what` names the field in the error, e.g. "checkpoint.replay.obs".
inline std::vector<uint8_t> base64_to_bytes(const std::string& text, const std::string& what) {
  auto value_of = [&](char c) -> uint32_t {
    if (c >= 'A' && c <= 'Z') return static_cast<uint32_t>(c - 'A');
    if (c >= 'a' && c <= 'z') return static_cast<uint32_t>(c - 'a' + 26);
    if (c >= '0' && c <= '9') return static_cast<uint32_t>(c - '0' + 52);
    if (c == '+') return 62;
    if (c == '/') return 63;
    throw ConfigError(what + ": invalid base64 character '" + std::string(1, c) + "'");
  };
  if (text.size() % 4 != 0) {
    throw ConfigError(what + ": base64 length " + std::to_string(text.size()) + " is not a multiple of 4");
  }
  std::vector<uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (size_t i = 0; i < text.size(); i += 4) {
    const int pad = (text[i + 3] == '=') + (text[i + 2] == '=');
    uint32_t v = (value_of(text[i]) << 18) | (value_of(text[i + 1]) << 12);
    if (pad < 2) v |= value_of(text[i + 2]) << 6;
    if (pad < 1) v |= value_of(text[i + 3]);
    out.push_back(static_cast<uint8_t>(v >> 16));
    if (pad < 2) out.push_back(static_cast<uint8_t>(v >> 8));
    if (pad < 1) out.push_back(static_cast<uint8_t>(v));
  }
  return out;
}

inline std::string floats_to_base64(const float* data, size_t count) {
  return bytes_to_base64(data, count * sizeof(float));
}

inline void base64_to_floats(const std::string& text, float* out, size_t count, const std::string& what) {
  const std::vector<uint8_t> bytes = base64_to_bytes(text, what);
  if (bytes.size() != count * sizeof(float)) {
    throw ConfigError(what + ": holds " + std::to_string(bytes.size() / sizeof(float)) +
                      " floats, expected " + std::to_string(count));
  }
  std::memcpy(out, bytes.data(), bytes.size());
}

}  // namespace gaitlab::host
