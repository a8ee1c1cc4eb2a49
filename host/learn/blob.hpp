#pragma once
// Float arrays in checkpoints. Those of a fixed size (weights, optimiser moments) go into the JSON as
// base64 of their bytes: exact round trip and about a quarter of the size of JSON numbers. Those that
// grow with the run (a replay buffer) are JSON binary values, which the run directory stores in a
// binary sidecar file beside the checkpoint (split_blobs / join_blobs below, the format in run_dir.hpp).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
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

// FNV-1a, 64 bit, over bytes: the sidecar's checksum. A hash, not a CRC, because it is five lines and
// it only has to catch a truncated, torn or swapped file, not correct one.
constexpr uint64_t kFnv1a64Init = 14695981039346656037ull;
inline uint64_t fnv1a64(const void* data, size_t size, uint64_t h = kFnv1a64Init) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// A checkpoint as it is stored: `text`, the JSON with every binary value replaced by a reference
// {"blob": {"offset": o, "bytes": n}}, and `blobs`, the referenced byte ranges in file order (pointing
// into the state split, which must outlive this). Offsets count from `first_offset`, where the
// sidecar's bytes start after its header.
struct SplitCheckpoint {
  struct Span {
    const uint8_t* data;
    size_t size;
  };
  nlohmann::json text;
  std::vector<Span> blobs;
  size_t bytes = 0;  // first_offset + the blobs' sizes: the sidecar's whole length
};

inline SplitCheckpoint split_blobs(const nlohmann::json& state, size_t first_offset) {
  SplitCheckpoint out;
  out.bytes = first_offset;
  auto walk = [&out](auto& self, const nlohmann::json& in) -> nlohmann::json {
    if (in.is_binary()) {
      const auto& bytes = in.get_binary();
      out.blobs.push_back({bytes.data(), bytes.size()});
      nlohmann::json ref = {{"blob", {{"offset", out.bytes}, {"bytes", bytes.size()}}}};
      out.bytes += bytes.size();
      return ref;
    }
    if (!in.is_structured()) return in;
    nlohmann::json copy = in.is_object() ? nlohmann::json::object() : nlohmann::json::array();
    if (in.is_object()) {
      for (const auto& [key, value] : in.items()) copy[key] = self(self, value);
    } else {
      for (const auto& value : in) copy.push_back(self(self, value));
    }
    return copy;
  };
  out.text = walk(walk, state);
  return out;
}

// The inverse: every {"blob": ...} reference in `text` replaced by its bytes of `sidecar` (`size`
// bytes, already checked against the checkpoint's record). A reference outside the sidecar is a
// ConfigError naming `file`.
inline nlohmann::json join_blobs(nlohmann::json text, const uint8_t* sidecar, size_t size, const std::string& file) {
  auto walk = [&](auto& self, nlohmann::json& j) -> void {
    if (j.is_object() && j.size() == 1 && j.contains("blob") && j["blob"].is_object()) {
      const auto& ref = j["blob"];
      const auto o = ref.find("offset");
      const auto n = ref.find("bytes");
      if (o == ref.end() || n == ref.end() || !o->is_number_unsigned() || !n->is_number_unsigned() ||
          o->get<uint64_t>() > size || n->get<uint64_t>() > size - o->get<uint64_t>()) {
        throw ConfigError("checkpoint: blob " + ref.dump() + " lies outside " + file + " (" + std::to_string(size) +
                          " bytes)");
      }
      const auto offset = static_cast<size_t>(o->get<uint64_t>());
      const auto bytes = static_cast<size_t>(n->get<uint64_t>());
      j = nlohmann::json::binary(std::vector<uint8_t>(sidecar + offset, sidecar + offset + bytes));
      return;
    }
    if (j.is_structured()) {
      for (auto& value : j) self(self, value);
    }
  };
  walk(walk, text);
  return text;
}

}  // namespace gaitlab::host
