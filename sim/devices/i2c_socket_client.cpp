#include "sim/devices/i2c_socket_client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace gaitlab::sim {
namespace {

constexpr size_t kMaxTransferBytes = 32;
constexpr size_t kHeaderBytes = 4;
// With a pump the wait is sliced so the pump runs often; without one it is a single wait on the fd.
constexpr int kPumpSliceMs = 1;

}  // namespace

I2cSocketClient::~I2cSocketClient() { close(); }

bool I2cSocketClient::connect(const std::string& path) {
  close();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) return false;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return false;
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    close();
    return false;
  }
  return true;
}

void I2cSocketClient::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool I2cSocketClient::write(uint8_t address, uint8_t reg, const uint8_t* data, size_t len) {
  if (len < 1 || len > kMaxTransferBytes) return false;
  std::array<uint8_t, kHeaderBytes + kMaxTransferBytes> req{};
  req[0] = 'W';
  req[1] = address;
  req[2] = reg;
  req[3] = static_cast<uint8_t>(len);
  std::memcpy(req.data() + kHeaderBytes, data, len);
  return transact(req.data(), kHeaderBytes + len, nullptr, 0);
}

bool I2cSocketClient::read(uint8_t address, uint8_t reg, uint8_t* out, size_t len) {
  if (len < 1 || len > kMaxTransferBytes) return false;
  const uint8_t req[kHeaderBytes] = {'R', address, reg, static_cast<uint8_t>(len)};
  return transact(req, kHeaderBytes, out, len);
}

bool I2cSocketClient::transact(const uint8_t* request, size_t request_len, uint8_t* out, size_t out_len) {
  last_status_ = -1;
  if (fd_ < 0) return false;
  uint8_t status = 0;
  if (!send_all(request, request_len) || !receive_exact(&status, 1)) {
    close();
    return false;
  }
  last_status_ = status;
  if (status == 1) return false;  // NACK: a valid answer, the connection stays usable
  if (status != 0) {
    close();
    return false;
  }
  if (out_len > 0 && !receive_exact(out, out_len)) {
    close();
    return false;
  }
  return true;
}

bool I2cSocketClient::send_all(const uint8_t* data, size_t len) {
  size_t sent = 0;
  while (sent < len) {
    const ssize_t n = ::send(fd_, data + sent, len - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    sent += static_cast<size_t>(n);
  }
  return true;
}

bool I2cSocketClient::receive_exact(uint8_t* out, size_t len) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms_);
  size_t got = 0;
  while (got < len) {
    if (pump_) pump_();
    const ssize_t n = ::recv(fd_, out + got, len - got, MSG_DONTWAIT);
    if (n > 0) {
      got += static_cast<size_t>(n);
      continue;
    }
    if (n == 0) return false;  // the server closed the connection
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    pollfd pfd{fd_, POLLIN, 0};
    ::poll(&pfd, 1, pump_ ? kPumpSliceMs : static_cast<int>(left));
  }
  return true;
}

}  // namespace gaitlab::sim
