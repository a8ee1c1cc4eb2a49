#include "sim/devices/i2c_socket_server.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace gaitlab::sim {
namespace {

constexpr size_t kHeaderBytes = 4;  // op, addr, reg, n

std::runtime_error socket_error(const std::string& what, const std::string& path, int err) {
  return std::runtime_error("i2c socket " + path + ": " + what + ": " + std::strerror(err));
}

}  // namespace

I2cSocketServer::I2cSocketServer(std::string path) : path_(std::move(path)) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.empty() || path_.size() >= sizeof(addr.sun_path)) {
    throw std::runtime_error("i2c socket " + path_ + ": path must be 1.." +
                             std::to_string(sizeof(addr.sun_path) - 1) + " characters");
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);

  // Replace a socket left by an earlier run, but never delete a regular file someone named by mistake.
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) throw std::runtime_error("i2c socket " + path_ + ": exists and is not a socket");
    ::unlink(path_.c_str());
  }

  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw socket_error("socket", path_, errno);
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0 ||
      ::listen(listen_fd_, 4) != 0) {
    const int err = errno;
    ::close(listen_fd_);
    listen_fd_ = -1;
    throw socket_error("bind/listen", path_, err);
  }
}

I2cSocketServer::~I2cSocketServer() {
  close_client();
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    ::unlink(path_.c_str());
  }
}

void I2cSocketServer::attach(uint8_t address, I2cDevice& device) { devices_[address] = &device; }

void I2cSocketServer::poll() {
  if (client_fd_ < 0) {
    client_fd_ = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (client_fd_ < 0) return;  // nobody waiting (EAGAIN) or the client gave up: try next time
    pending_.clear();
  }
  handle_client_bytes();
}

std::vector<int> I2cSocketServer::fds() const {
  std::vector<int> out{listen_fd_};
  if (client_fd_ >= 0) out.push_back(client_fd_);
  return out;
}

void I2cSocketServer::handle_client_bytes() {
  bool peer_closed = false;
  std::array<uint8_t, 256> buf{};
  for (;;) {
    const ssize_t n = ::recv(client_fd_, buf.data(), buf.size(), 0);
    if (n > 0) {
      pending_.insert(pending_.end(), buf.begin(), buf.begin() + n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    peer_closed = true;  // orderly shutdown or a hard error: either way the client is gone
    break;
  }
  // Requests that arrived before a close are still carried out: a write is a write.
  if (!serve_pending() || peer_closed) close_client();
}

bool I2cSocketServer::serve_pending() {
  size_t pos = 0;
  bool keep = true;
  while (pending_.size() - pos >= kHeaderBytes) {
    const uint8_t* req = pending_.data() + pos;
    const uint8_t op = req[0];
    const uint8_t address = req[1];
    const uint8_t reg = req[2];
    const size_t len = req[3];
    if ((op != 'W' && op != 'R') || len < 1 || len > kMaxTransferBytes) {
      const uint8_t status = kStatusMalformed;
      send_reply(&status, 1);
      keep = false;  // the stream has lost its framing; the client reconnects
      break;
    }
    const size_t request_bytes = kHeaderBytes + (op == 'W' ? len : 0);
    if (pending_.size() - pos < request_bytes) break;  // the rest is still on its way

    // An address with bit 7 set cannot hold a 7-bit device: it is answered like any empty address.
    const auto it = devices_.find(address);
    std::array<uint8_t, 1 + kMaxTransferBytes> reply{};
    size_t reply_bytes = 1;
    if (it == devices_.end()) {
      reply[0] = kStatusNack;
    } else if (op == 'W') {
      it->second->write(reg, req + kHeaderBytes, len);
      reply[0] = kStatusAck;
    } else {
      it->second->read(reg, reply.data() + 1, len);
      reply[0] = kStatusAck;
      reply_bytes += len;
    }
    ++transactions_;
    pos += request_bytes;
    if (!send_reply(reply.data(), reply_bytes)) {
      keep = false;
      break;
    }
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pos));
  return keep;
}

bool I2cSocketServer::send_reply(const uint8_t* data, size_t len) {
  size_t sent = 0;
  while (sent < len) {
    const ssize_t n = ::send(client_fd_, data + sent, len - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    // A client that leaves replies unread until the socket buffer fills is not doing one transaction
    // at a time: drop it rather than block the emulator.
    if (n <= 0) return false;
    sent += static_cast<size_t>(n);
  }
  return true;
}

void I2cSocketServer::close_client() {
  if (client_fd_ >= 0) ::close(client_fd_);
  client_fd_ = -1;
  pending_.clear();
}

}  // namespace gaitlab::sim
