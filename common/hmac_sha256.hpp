#pragma once
// SHA-256 (FIPS 180-4) and HMAC-SHA256 (RFC 2104), freestanding: no heap, no STL, so the boards
// and hostd answer a link challenge with the same code. Not constant-time and not hardened against
// side channels: it authenticates a HELLO on a robot's link, nothing more.
#include "common/compat.hpp"
#include "common/messages.hpp"

namespace gaitlab {

constexpr size_t kSha256Size = 32;
constexpr size_t kSha256BlockSize = 64;

// Incremental hashing, so HMAC can hash the padded key and the message without joining them.
class Sha256 {
 public:
  Sha256();
  void update(const uint8_t* data, size_t len);
  void finish(uint8_t out[kSha256Size]);  // the object must be re-constructed before reuse

 private:
  void compress(const uint8_t block[kSha256BlockSize]);

  uint32_t state_[8];
  uint8_t block_[kSha256BlockSize];
  size_t block_len_;
  uint64_t total_bytes_;
};

void sha256(const uint8_t* msg, size_t msg_len, uint8_t out[kSha256Size]);

void hmac_sha256(const uint8_t* key, size_t key_len, const uint8_t* msg, size_t msg_len,
                 uint8_t out[kSha256Size]);

// HELLO's auth: the first 8 bytes of HMAC-SHA256(secret, challenge_le32 || nonce_le32), where
// challenge is what the board put in its HEARTBEATs on this connection (docs/protocol.md, "Who
// drives the robot"). The nonce makes each HELLO's answer differ even under one challenge.
void hello_auth(const uint8_t* secret, size_t len, uint32_t challenge, uint32_t nonce,
                uint8_t out[proto::kHelloAuthSize]);

}  // namespace gaitlab
