#pragma once
// The devices and the host around a real brat-node process in the tests: a FakeSsc32 on a pty
// (the controller's serial port), an MPU6050 register file on the I2C socket, a host over TCP, and
// starting brat-node with them.
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/frame.hpp"
#include "firmware/pi/fakes/fake_ssc32.hpp"
#include "tests/integration/child_process.hpp"
#include "tests/integration/test_support.hpp"

namespace gaitlab::test::pi_rig {

using namespace std::chrono_literals;

// A FakeSsc32 answering on the master side of a pty; the slave's name is the "serial port".
class PtySsc32 {
 public:
  PtySsc32() {
    char name[256] = {};
    REQUIRE(::openpty(&master_, &slave_, name, nullptr, nullptr) == 0);
    slave_name_ = name;
    termios tio{};
    ::tcgetattr(slave_, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave_, TCSANOW, &tio);
    thread_ = std::thread([this] { serve(); });
  }
  ~PtySsc32() {
    stop_ = true;
    thread_.join();
    ::close(slave_);
    ::close(master_);
  }
  const std::string& port() const { return slave_name_; }
  std::vector<std::string> lines() const {
    std::lock_guard lock(mutex_);
    return lines_;
  }
  bool saw_line(const std::string& line) const {
    for (const std::string& l : lines()) {
      if (l == line) return true;
    }
    return false;
  }
  // The serving thread may not have read the line yet when the node reports what it did.
  bool wait_line(const std::string& line, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!saw_line(line)) {
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
  }

 private:
  void serve() {
    std::string partial;
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 5) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(master_, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        partial += buf[i];
        if (buf[i] != '\r') continue;
        const std::string reply = controller_(partial);
        {
          std::lock_guard lock(mutex_);
          lines_.push_back(partial);
        }
        partial.clear();
        if (!reply.empty()) (void)!::write(master_, reply.data(), reply.size());
      }
    }
  }
  int master_ = -1;
  int slave_ = -1;
  std::string slave_name_;
  pi::FakeSsc32 controller_;
  mutable std::mutex mutex_;
  std::vector<std::string> lines_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// The I2C socket protocol of docs/brat.md in front of an MPU6050 register file at 0x68.
class SocketMpu {
 public:
  explicit SocketMpu(std::string path) : path_(std::move(path)) {
    regs_.fill(0);
    regs_[0x75] = 0x68;
    regs_[0x3B + 4] = 0x40;  // +Z = 16384 LSB
    ::unlink(path_.c_str());
    listen_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un sa{};
    sa.sun_family = AF_UNIX;
    std::strncpy(sa.sun_path, path_.c_str(), sizeof sa.sun_path - 1);
    REQUIRE(::bind(listen_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
    REQUIRE(::listen(listen_, 1) == 0);
    thread_ = std::thread([this] { serve(); });
  }
  ~SocketMpu() {
    stop_ = true;
    thread_.join();
    ::close(listen_);
    ::unlink(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  void serve() {
    int client = -1;
    std::vector<uint8_t> in;
    while (!stop_) {
      pollfd p{client >= 0 ? client : listen_, POLLIN, 0};
      if (::poll(&p, 1, 5) <= 0) continue;
      if (client < 0) {
        client = ::accept(listen_, nullptr, nullptr);
        continue;
      }
      uint8_t buf[64];
      const ssize_t n = ::read(client, buf, sizeof buf);
      if (n <= 0) {
        ::close(client);
        client = -1;
        in.clear();
        continue;
      }
      in.insert(in.end(), buf, buf + n);
      for (;;) {
        if (in.size() < 4) break;
        const uint8_t kind = in[0], addr = in[1], reg = in[2], len = in[3];
        std::vector<uint8_t> reply;
        if (kind == 'W') {
          if (in.size() < 4u + len) break;
          for (uint8_t i = 0; i < len; ++i) regs_[(reg + i) & 0xFF] = in[4 + i];
          reply.push_back(addr == 0x68 ? 0 : 1);
          in.erase(in.begin(), in.begin() + 4 + len);
        } else {
          reply.push_back(addr == 0x68 ? 0 : 1);
          if (addr == 0x68) {
            for (uint8_t i = 0; i < len; ++i) reply.push_back(regs_[(reg + i) & 0xFF]);
          }
          in.erase(in.begin(), in.begin() + 4);
        }
        (void)!::write(client, reply.data(), reply.size());
      }
    }
    if (client >= 0) ::close(client);
  }
  std::string path_;
  int listen_ = -1;
  std::array<uint8_t, 256> regs_{};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

inline bool wait_stderr(const test::ChildProcess& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (p.err().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

// The host's end: frames out, frames in with a deadline.
class Host {
 public:
  explicit Host(int fd) : fd_(fd) {}
  ~Host() { close(); }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  int fd() const { return fd_; }
  template <typename T>
  void send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = tx_.write(msg, buf, sizeof buf);
    send_raw(buf, n);
  }
  void send_raw(const uint8_t* data, size_t n) {
    REQUIRE(::send(fd_, data, n, MSG_NOSIGNAL) == static_cast<ssize_t>(n));
  }
  // True once the node has closed its end (every byte it sent before is read and kept).
  bool wait_closed(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!read_available()) return true;
    }
    return false;
  }
  template <typename T>
  bool receive(T& out, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!read_available()) return false;
      for (size_t i = 0; i < frames_.size(); ++i) {
        if (proto::decode_frame(frames_[i], out)) {
          frames_.erase(frames_.begin(), frames_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
          return true;
        }
      }
    }
    return false;
  }

 private:
  // Waits up to 10 ms for bytes and keeps the frames they complete; false once the node closed.
  bool read_available() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 10) <= 0) return true;
    uint8_t buf[256];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return false;
    for (ssize_t i = 0; i < n; ++i) {
      if (rx_.push(buf[i])) frames_.push_back(rx_.frame());
    }
    return true;
  }

  int fd_;
  proto::FrameWriter tx_;
  proto::FrameReceiver rx_;
  std::vector<proto::Frame> frames_;
};

// brat-node with a pty SSC-32 and a socket MPU6050, listening on a free loopback port.
class BratNodeRig {
 public:
  explicit BratNodeRig(const std::string& name, std::vector<std::string> extra_args = {})
      : mpu_("/tmp/gaitlab-test-pi-" + name + "-" + std::to_string(::getpid()) + ".sock"),
        node_(args(extra_args)) {
    const std::string marker = "host link on tcp://127.0.0.1:";
    REQUIRE(wait_stderr(node_, marker, 5s));
    const std::string err = node_.err();
    port_ = static_cast<uint16_t>(std::stoi(err.substr(err.find(marker) + marker.size())));
  }
  uint16_t port() const { return port_; }
  int connect() const { return test::connect_loopback(port_); }
  const PtySsc32& controller() const { return controller_; }
  test::ChildProcess& node() { return node_; }
  bool wait_log(const std::string& text, std::chrono::milliseconds timeout = 5s) const {
    return wait_stderr(node_, text, timeout);
  }
  // Moves the controller received (lines with a pulse width for a channel).
  size_t move_count() const {
    size_t n = 0;
    for (const std::string& l : controller_.lines()) {
      if (l.find('P') != std::string::npos && l[0] == '#') ++n;
    }
    return n;
  }

 private:
  std::vector<std::string> args(const std::vector<std::string>& extra) const {
    std::vector<std::string> a = {test::bin("brat-node"), "--ssc32", controller_.port(), "--i2c",
                                  "unix:" + mpu_.path(), "--listen", "tcp://127.0.0.1:0"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  PtySsc32 controller_;
  SocketMpu mpu_;
  test::ChildProcess node_;
  uint16_t port_ = 0;
};

}  // namespace gaitlab::test::pi_rig
