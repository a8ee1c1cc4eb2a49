#include "firmware/pi/secret_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace gaitlab::pi {

std::string read_secret_file(const std::string& path) {
  const std::string what = "secret file '" + path + "'";
  // Opened first, checked through the descriptor: the file checked is the file read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw SecretFileError("cannot read " + what + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw SecretFileError(what + " is not a regular file");
  }
  if ((st.st_mode & (S_IROTH | S_IWOTH)) != 0) {
    ::close(fd);
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw SecretFileError(what + " is readable or writable by every user (mode " + mode +
                          "); make it private first: chmod 600 " + path);
  }
  std::string secret;
  char buf[256];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string err = std::strerror(errno);
      ::close(fd);
      throw SecretFileError("cannot read " + what + ": " + err);
    }
    if (n == 0) break;
    secret.append(buf, static_cast<size_t>(n));
    if (secret.size() > kMaxSecretBytes + 2) break;
  }
  ::close(fd);
  // An editor's final line break is not part of the secret; hostd and brat-node must agree on it.
  if (!secret.empty() && secret.back() == '\n') secret.pop_back();
  if (!secret.empty() && secret.back() == '\r') secret.pop_back();
  if (secret.empty()) throw SecretFileError(what + " is empty");
  if (secret.size() > kMaxSecretBytes) {
    throw SecretFileError(what + " holds more than " + std::to_string(kMaxSecretBytes) +
                          " bytes; a secret is one line");
  }
  return secret;
}

}  // namespace gaitlab::pi
