// The real brat-node binary against in-test devices: a FakeSsc32 on a pty (the controller's serial
// port), an MPU6050 register file on the I2C socket, and a host over TCP.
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
#include "firmware/pi/byte_link.hpp"
#include "firmware/pi/fake_ssc32.hpp"
#include "firmware/pi/host_link.hpp"
#include "firmware/pi/ssc32_driver.hpp"
#include "tests/integration/child_process.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab;
using namespace std::chrono_literals;

namespace {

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

bool wait_stderr(const test::ChildProcess& p, const std::string& text, std::chrono::milliseconds timeout) {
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
  template <typename T>
  void send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = tx_.write(msg, buf, sizeof buf);
    REQUIRE(::send(fd_, buf, n, MSG_NOSIGNAL) == static_cast<ssize_t>(n));
  }
  template <typename T>
  bool receive(T& out, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      uint8_t buf[256];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return false;
      for (ssize_t i = 0; i < n; ++i) {
        if (rx_.push(buf[i])) frames_.push_back(rx_.frame());
      }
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
  int fd_;
  proto::FrameWriter tx_;
  proto::FrameReceiver rx_;
  std::vector<proto::Frame> frames_;
};

}  // namespace

TEST_CASE("the tty link talks to an SSC-32 on a pty", "[pi][tty]") {
  PtySsc32 controller;
  pi::TtyByteLink link(controller.port(), 115200);
  pi::Ssc32Driver driver(link, 500ms);
  std::string version;
  REQUIRE(driver.version(version) == pi::Ssc32Status::Ok);
  CHECK(version == pi::FakeSsc32::kVersion);
  REQUIRE(driver.move({{0, 1700}}, 0) == pi::Ssc32Status::Ok);
  std::vector<int> pulses;
  REQUIRE(driver.read_pulses({0}, pulses) == pi::Ssc32Status::Ok);
  CHECK(pulses == std::vector<int>{1700});
}

TEST_CASE("reading from an SSC-32 port whose other end has closed returns by the deadline", "[pi][tty]") {
  // brat-node stopping after the emulator (or a USB adapter) went away: it asks the controller for
  // positions to hold, and must get "no reply", not spin in the read for ever.
  int master = -1;
  int slave = -1;
  REQUIRE(::openpty(&master, &slave, nullptr, nullptr, nullptr) == 0);
  const std::string path = ::ttyname(slave);
  pi::TtyByteLink link(path, 115200);
  ::close(slave);
  ::close(master);
  uint8_t buf[4];
  const auto start = std::chrono::steady_clock::now();
  CHECK(link.read(buf, sizeof buf, start + 200ms) == 0);
  CHECK(std::chrono::steady_clock::now() - start < 2s);
  pi::Ssc32Driver driver(link, 100ms);
  std::vector<int> pulses;
  CHECK(driver.read_pulses({0}, pulses) != pi::Ssc32Status::Ok);
}

TEST_CASE("the host serial link opens a pty at 250000 baud and notices its hang-up", "[pi][tty]") {
  int master = -1, slave = -1;
  char name[256] = {};
  REQUIRE(::openpty(&master, &slave, name, nullptr, nullptr) == 0);
  {
    pi::SerialHostLink link(name, 250000);
    const uint8_t hello[3] = {1, 0, 2};
    link.write(hello, sizeof hello);
    uint8_t got[3] = {};
    size_t n = 0;
    const auto deadline = std::chrono::steady_clock::now() + 2s;
    while (n < 3 && std::chrono::steady_clock::now() < deadline) {
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, 10) > 0) n += static_cast<size_t>(std::max<ssize_t>(0, ::read(master, got + n, 3 - n)));
    }
    REQUIRE(n == 3);
    CHECK(got[2] == 2);

    // The other end goes away: the link notices the hang-up instead of spinning on it.
    ::close(master);
    master = -1;
    uint8_t buf[8];
    const auto hangup_deadline = std::chrono::steady_clock::now() + 2s;
    while (link.connected() && std::chrono::steady_clock::now() < hangup_deadline) {
      CHECK(link.read(buf, sizeof buf) == 0);
    }
    CHECK_FALSE(link.connected());
  }
  ::close(slave);
}

TEST_CASE("brat-node serves a host over TCP with the SSC-32 on a pty and the MPU6050 on a socket",
          "[pi][binary]") {
  PtySsc32 controller;
  SocketMpu mpu("/tmp/gaitlab-test-pi-live-" + std::to_string(::getpid()) + ".sock");
  test::ChildProcess node({test::bin("brat-node"), "--ssc32", controller.port(), "--i2c",
                           "unix:" + mpu.path(), "--listen", "tcp://127.0.0.1:0"});
  const std::string marker = "host link on tcp://127.0.0.1:";
  REQUIRE(wait_stderr(node, marker, 5s));
  const std::string err = node.err();
  const uint16_t port = static_cast<uint16_t>(std::stoi(err.substr(err.find(marker) + marker.size())));
  CHECK(err.find("SSC32-V2.50USB") != std::string::npos);
  CHECK(err.find("MPU6050 on unix:" + mpu.path() + " ready") != std::string::npos);

  Host host(gaitlab::test::connect_loopback(port));
  host.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 99u, 0, {}});
  proto::Capabilities caps{};
  REQUIRE(host.receive(caps, 5s));
  CHECK(caps.nonce_echo == 99u);
  CHECK(caps.robot == proto::RobotKind::Brat);
  CHECK(caps.joint_count == 6);

  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.duration_ms = 20;
  cmd.count = 6;
  const int16_t targets[6] = {1600, 1500, 1500, 1400, 1500, 1500};
  for (int i = 0; i < 6; ++i) cmd.targets[i] = targets[i];
  host.send(cmd);
  proto::SensorSample sample{};
  REQUIRE(host.receive(sample, 5s));
  CHECK(controller.saw_line("#16P1600#17P1500#18P1500#2P1600#1P1500#0P1500T20\r"));
  CHECK(sample.positions[0] == 1600);
  CHECK(sample.positions[3] == 1400);
  CHECK(sample.accel_raw[2] == 16384);

  // The host goes away: the watchdog fires and the pose is held, not released.
  host.close();
  REQUIRE(wait_stderr(node, "link timeout", 5s));
  CHECK(controller.wait_line("#16P1600#17P1500#18P1500#2P1600#1P1500#0P1500T0\r", 2s));

  node.signal(SIGTERM);
  const auto code = node.wait_exit(5s);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
}
