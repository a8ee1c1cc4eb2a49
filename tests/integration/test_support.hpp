#pragma once
// What the tests that run programs share besides ChildProcess: a scratch directory of their own, the
// port a program bound and a connection to it, and polling a condition up to a deadline (never a bare sleep).
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>

namespace gaitlab::test {

// An empty <temp>/<prefix>-<name>-<pid>: the pid keeps parallel ctest processes apart.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (prefix + "-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The port in a log line "<marker><port>" of a program told to listen on port 0. Binding port 0
// itself is the only race-free way to a free port: one probed and closed first can be taken by
// any other test's socket before the program binds it.
inline int port_after(const std::string& log, const std::string& marker) {
  const size_t at = log.find(marker);
  if (at == std::string::npos) throw std::runtime_error("port_after: no '" + marker + "' in the log");
  return std::stoi(log.substr(at + marker.size()));
}

// A client socket connected to 127.0.0.1:port (a program under test listening there).
inline int connect_loopback(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("connect_loopback: socket() failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    throw std::runtime_error("connect_loopback: nothing listens on 127.0.0.1:" + std::to_string(port));
  }
  return fd;
}

// Polls until pred holds; false at the deadline.
template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling interval of a condition with a deadline
  }
  return pred();
}

}  // namespace gaitlab::test
