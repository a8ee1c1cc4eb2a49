#include "firmware/pi/i2c_bus.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace gaitlab::pi {
namespace {

constexpr uint8_t kStatusAck = 0;
constexpr char kUnixPrefix[] = "unix:";

bool valid_transfer(uint8_t addr, size_t len) { return addr <= 0x7F && len >= 1 && len <= kMaxI2cTransfer; }

}  // namespace

// --- i2c-dev ---------------------------------------------------------------------------------------

I2cDevBus::I2cDevBus(const std::string& path) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot open I2C bus '" + path + "': " + std::strerror(errno));
}

I2cDevBus::~I2cDevBus() {
  if (fd_ >= 0) ::close(fd_);
}

bool I2cDevBus::write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t len) {
  if (!valid_transfer(addr, len)) return false;
  uint8_t buf[kMaxI2cTransfer + 1];
  buf[0] = reg;
  std::memcpy(buf + 1, data, len);
  i2c_msg msg{};
  msg.addr = addr;
  msg.flags = 0;
  msg.len = static_cast<uint16_t>(len + 1);
  msg.buf = buf;
  i2c_rdwr_ioctl_data xfer{&msg, 1};
  return ioctl(fd_, I2C_RDWR, &xfer) == 1;
}

bool I2cDevBus::read(uint8_t addr, uint8_t reg, uint8_t* out, size_t len) {
  if (!valid_transfer(addr, len)) return false;
  uint8_t reg_byte = reg;
  i2c_msg msgs[2] = {};
  msgs[0].addr = addr;
  msgs[0].flags = 0;
  msgs[0].len = 1;
  msgs[0].buf = &reg_byte;
  msgs[1].addr = addr;
  msgs[1].flags = I2C_M_RD;
  msgs[1].len = static_cast<uint16_t>(len);
  msgs[1].buf = out;
  i2c_rdwr_ioctl_data xfer{msgs, 2};
  return ioctl(fd_, I2C_RDWR, &xfer) == 2;
}

// --- socket ----------------------------------------------------------------------------------------

I2cSocketBus::I2cSocketBus(std::string path, std::chrono::milliseconds timeout)
    : path_(std::move(path)), timeout_(timeout) {}

I2cSocketBus::~I2cSocketBus() { disconnect(); }

void I2cSocketBus::disconnect() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool I2cSocketBus::ensure_connected() {
  if (fd_ >= 0) return true;
  sockaddr_un sa{};
  sa.sun_family = AF_UNIX;
  if (path_.size() >= sizeof sa.sun_path) return false;
  std::memcpy(sa.sun_path, path_.c_str(), path_.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&sa), sizeof sa) != 0) {
    ::close(fd);
    return false;
  }
  fd_ = fd;
  return true;
}

bool I2cSocketBus::transact(const uint8_t* request, size_t len, uint8_t* reply, size_t reply_len) {
  if (!ensure_connected()) return false;
  const auto deadline = std::chrono::steady_clock::now() + timeout_;
  size_t sent = 0;
  while (sent < len) {
    const ssize_t n = ::send(fd_, request + sent, len - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd_, POLLOUT, 0};
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() > 0 && ::poll(&p, 1, static_cast<int>(left.count())) > 0) continue;
    }
    disconnect();
    return false;
  }
  size_t got = 0;
  while (got < reply_len) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    pollfd p{fd_, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
    const ssize_t n = ::recv(fd_, reply + got, reply_len - got, MSG_DONTWAIT);
    if (n > 0) {
      got += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    break;  // closed by the server
  }
  if (got == reply_len) return true;
  // A half-answered transaction leaves the stream out of step: start over on a fresh connection.
  disconnect();
  return false;
}

bool I2cSocketBus::write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t len) {
  if (!valid_transfer(addr, len)) return false;
  std::vector<uint8_t> req{'W', addr, reg, static_cast<uint8_t>(len)};
  req.insert(req.end(), data, data + len);
  uint8_t status = 0xFF;
  return transact(req.data(), req.size(), &status, 1) && status == kStatusAck;
}

bool I2cSocketBus::read(uint8_t addr, uint8_t reg, uint8_t* out, size_t len) {
  if (!valid_transfer(addr, len)) return false;
  const uint8_t req[4] = {'R', addr, reg, static_cast<uint8_t>(len)};
  uint8_t status = 0xFF;
  if (!transact(req, sizeof req, &status, 1)) return false;
  if (status != kStatusAck) {
    // A malformed-request answer (2) comes with the server closing the connection.
    if (status != 1) disconnect();
    return false;
  }
  uint8_t data[kMaxI2cTransfer];
  if (!transact(nullptr, 0, data, len)) return false;
  std::memcpy(out, data, len);
  return true;
}

std::unique_ptr<I2cBus> open_i2c_bus(const std::string& spec) {
  const size_t prefix = sizeof kUnixPrefix - 1;
  if (spec.compare(0, prefix, kUnixPrefix) == 0) {
    if (spec.size() == prefix) throw std::runtime_error("--i2c '" + spec + "': the socket path is empty");
    return std::make_unique<I2cSocketBus>(spec.substr(prefix));
  }
  return std::make_unique<I2cDevBus>(spec);
}

}  // namespace gaitlab::pi
