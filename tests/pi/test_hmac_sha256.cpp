// common/hmac_sha256 against the published vectors: FIPS 180-4's examples and RFC 4231's HMAC
// test cases 1, 2 and 6 (a key longer than a block). hello_auth's vector was computed with
// Python's hmac module, which shares no code with ours.
#include <catch2/catch.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "common/hmac_sha256.hpp"

namespace {

std::string hex(const uint8_t* p, size_t n) {
  std::string s;
  char b[3];
  for (size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", p[i]);
    s += b;
  }
  return s;
}

const uint8_t* bytes(const std::string& s) { return reinterpret_cast<const uint8_t*>(s.data()); }

std::string sha_hex(const std::string& msg) {
  uint8_t out[gaitlab::kSha256Size];
  gaitlab::sha256(bytes(msg), msg.size(), out);
  return hex(out, sizeof out);
}

std::string hmac_hex(const std::vector<uint8_t>& key, const std::string& msg) {
  uint8_t out[gaitlab::kSha256Size];
  gaitlab::hmac_sha256(key.data(), key.size(), bytes(msg), msg.size(), out);
  return hex(out, sizeof out);
}

}  // namespace

TEST_CASE("SHA-256 gives the FIPS 180-4 digests, the two-block padding included", "[hmac]") {
  CHECK(sha_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // 56 bytes: the length no longer fits the first block.
  CHECK(sha_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST_CASE("SHA-256 fed in pieces equals SHA-256 fed at once", "[hmac]") {
  const std::string msg(1000, 'a');
  uint8_t whole[gaitlab::kSha256Size];
  gaitlab::sha256(bytes(msg), msg.size(), whole);
  gaitlab::Sha256 h;
  for (size_t i = 0; i < msg.size(); i += 7) h.update(bytes(msg) + i, std::min<size_t>(7, msg.size() - i));
  uint8_t pieces[gaitlab::kSha256Size];
  h.finish(pieces);
  CHECK(hex(whole, 32) == hex(pieces, 32));
}

TEST_CASE("HMAC-SHA256 gives RFC 4231's test cases 1, 2 and 6", "[hmac]") {
  CHECK(hmac_hex(std::vector<uint8_t>(20, 0x0b), "Hi There") ==
        "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  CHECK(hmac_hex({'J', 'e', 'f', 'e'}, "what do ya want for nothing?") ==
        "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  CHECK(hmac_hex(std::vector<uint8_t>(131, 0xaa), "Test Using Larger Than Block-Size Key - Hash Key First") ==
        "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
}

TEST_CASE("hello_auth is HMAC-SHA256 of the little-endian challenge and nonce, cut to 8 bytes", "[hmac]") {
  const std::string secret = "brat secret";
  uint8_t auth[gaitlab::proto::kHelloAuthSize];
  gaitlab::hello_auth(bytes(secret), secret.size(), 0x12345678u, 99u, auth);
  CHECK(hex(auth, sizeof auth) == "ceb7059c25a16cef");
  uint8_t other[gaitlab::proto::kHelloAuthSize];
  gaitlab::hello_auth(bytes(secret), secret.size(), 0x12345679u, 99u, other);
  CHECK(hex(other, sizeof other) != hex(auth, sizeof auth));
}
