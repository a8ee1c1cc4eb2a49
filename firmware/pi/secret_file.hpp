#pragma once
// The shared secret of the TCP host link (docs/brat.md, "Who drives the robot"), read the same way
// by brat-node and hostd: the whole file, without its trailing line break. A file that other users
// can read is refused, since anyone who reads it can drive the robot.
#include <stdexcept>
#include <string>

namespace gaitlab::pi {

class SecretFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The most a secret file may hold: a secret, not a document.
constexpr size_t kMaxSecretBytes = 1024;

// Throws SecretFileError naming the path: missing, not a regular file, readable or writable by
// others, empty, or longer than kMaxSecretBytes.
std::string read_secret_file(const std::string& path);

}  // namespace gaitlab::pi
