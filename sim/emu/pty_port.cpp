#include "sim/emu/pty_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <iostream>
#include <stdexcept>

namespace gaitlab::sim {
namespace {

constexpr size_t kMaxPending = 64 * 1024;  // a port nobody reads loses old bytes, like a UART
constexpr int kStaleBacklogBytes = 2048;    // ~5 s of heartbeats

int g_signal_pipe[2] = {-1, -1};

void on_signal(int sig) {
  const unsigned char s = static_cast<unsigned char>(sig);
  [[maybe_unused]] ssize_t n = ::write(g_signal_pipe[1], &s, 1);
}

void make_link(const std::string& target, const std::string& path) {
  struct stat st {};
  if (lstat(path.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) {
      throw std::runtime_error("refusing to overwrite '" + path + "': it exists and is not a symlink");
    }
    if (unlink(path.c_str()) != 0) {
      throw std::runtime_error("cannot remove stale symlink '" + path + "': " + std::strerror(errno));
    }
  }
  if (symlink(target.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot create symlink '" + path + "' -> '" + target + "': " + std::strerror(errno));
  }
}

}  // namespace

PtyPort::PtyPort(const std::string& link_path) : link_path_(link_path) {
  char name[256] = {};
  if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0) {
    throw std::runtime_error(std::string("openpty failed: ") + std::strerror(errno));
  }
  slave_name_ = name;
  termios tio {};
  tcgetattr(slave_, &tio);
  cfmakeraw(&tio);
  tcsetattr(slave_, TCSANOW, &tio);
  // The slave stays open in this process for its whole life: the master then never sees EIO/HUP
  // when the host closes the port and opens it again.
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  try {
    make_link(slave_name_, link_path_);
  } catch (...) {
    close(slave_);
    close(master_);
    throw;
  }
}

PtyPort::~PtyPort() {
  unlink(link_path_.c_str());
  close(slave_);
  close(master_);
}

size_t PtyPort::read(uint8_t* buf, size_t cap) {
  const ssize_t n = ::read(master_, buf, cap);
  return n > 0 ? static_cast<size_t>(n) : 0;
}

void PtyPort::write(const uint8_t* data, size_t len) {
  pending_.insert(pending_.end(), data, data + len);
  flush();
}

void PtyPort::flush() {
  while (!pending_.empty()) {
    const ssize_t n = ::write(master_, pending_.data(), pending_.size());
    if (n <= 0) break;
    pending_.erase(pending_.begin(), pending_.begin() + n);
  }
  if (pending_.size() > kMaxPending) pending_.erase(pending_.begin(), pending_.end() - kMaxPending);
  // Our own slave fd is never read, so with no host attached the board's bytes pile up in the
  // slave's input queue and a host opening the port would get seconds of stale frames. An attached
  // host drains the queue continuously; a backlog this deep means nobody is reading.
  int queued = 0;
  if (ioctl(slave_, FIONREAD, &queued) == 0 && queued > kStaleBacklogBytes) tcflush(slave_, TCIFLUSH);
}

SignalPipe::SignalPipe() {
  if (g_signal_pipe[0] < 0 && pipe2(g_signal_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw std::runtime_error(std::string("pipe failed: ") + std::strerror(errno));
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

int SignalPipe::fd() const { return g_signal_pipe[0]; }

int SignalPipe::take() const {
  unsigned char s = 0;
  return ::read(g_signal_pipe[0], &s, 1) == 1 ? s : 0;
}

const char* SignalPipe::name(int sig) { return sig == SIGINT ? "SIGINT" : "SIGTERM"; }

void print_event(const nlohmann::json& event) { std::cout << event.dump() << '\n' << std::flush; }

double wall_now_s() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

}  // namespace gaitlab::sim
