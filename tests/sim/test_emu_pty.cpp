// Runs the real gaitlab-emu binary on a pty: it announces itself, heartbeats arrive on the symlink,
// and SIGTERM ends it cleanly.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>

#include "common/frame.hpp"

extern char** environ;
namespace proto = gaitlab::proto;

namespace {

using Clock = std::chrono::steady_clock;

struct Child {
  pid_t pid = -1;
  int out_fd = -1;
  std::string buffered;

  // Reads stdout until a full line arrives or the deadline passes.
  bool read_line(std::string& line, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto nl = buffered.find('\n');
      if (nl != std::string::npos) {
        line = buffered.substr(0, nl);
        buffered.erase(0, nl + 1);
        return true;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return false;
      pollfd p{out_fd, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buf[512];
      const ssize_t n = read(out_fd, buf, sizeof buf);
      if (n <= 0) return false;
      buffered.append(buf, static_cast<size_t>(n));
    }
  }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    if (out_fd >= 0) close(out_fd);
  }
};

bool spawn_emu(Child& child, const std::vector<std::string>& args) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return false;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 1);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  std::vector<char*> argv;
  const std::string exe = std::string(GAITLAB_BIN_DIR) + "/gaitlab-emu";
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const int rc = posix_spawn(&child.pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  child.out_fd = pipe_fds[0];
  return rc == 0;
}

int wait_exit(Child& child, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    int status = 0;
    if (waitpid(child.pid, &status, WNOHANG) == child.pid) {
      child.pid = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    poll(nullptr, 0, 5);
  }
  return -1;
}

}  // namespace

TEST_CASE("gaitlab-emu listens on a pty, heartbeats, answers HELLO across reopens and exits 0 on SIGTERM") {
  const std::string link = "/tmp/gaitlab-emu-test-" + std::to_string(getpid());
  Child child;
  REQUIRE(spawn_emu(child, {"--robot", "mega", "--pty", link, "--seed", "9"}));
  std::string line;
  REQUIRE(child.read_line(line, std::chrono::seconds(10)));
  CHECK(line.find("\"event\":\"listening\"") != std::string::npos);
  CHECK(line.find(link) != std::string::npos);

  // Twice: the host closing and reopening the port must not disturb the emulator.
  for (int session = 0; session < 2; ++session) {
    const int fd = open(link.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    REQUIRE(fd >= 0);
    proto::FrameReceiver rx;
    int heartbeats = 0;
    bool got_caps = false;
    uint8_t hello[proto::kMaxWireFrame];
    proto::FrameWriter writer;
    const size_t hello_len = writer.write(
        proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, static_cast<uint32_t>(77 + session), 0, {}},
        hello, sizeof hello);
    bool hello_sent = false;
    const auto deadline = Clock::now() + std::chrono::seconds(5);
    while ((heartbeats < 2 || !got_caps) && Clock::now() < deadline) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      uint8_t buf[256];
      const ssize_t n = read(fd, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        if (!rx.push(buf[i])) continue;
        proto::Heartbeat hb{};
        proto::Capabilities caps{};
        if (proto::decode_frame(rx.frame(), hb)) ++heartbeats;
        if (proto::decode_frame(rx.frame(), caps)) got_caps = caps.nonce_echo == static_cast<uint32_t>(77 + session);
      }
      // Like hostd: HELLO only after the board's first heartbeat.
      if (heartbeats > 0 && !hello_sent) {
        REQUIRE(write(fd, hello, hello_len) == static_cast<ssize_t>(hello_len));
        hello_sent = true;
      }
    }
    close(fd);
    CHECK(heartbeats >= 2);
    CHECK(got_caps);
  }

  REQUIRE(kill(child.pid, SIGTERM) == 0);
  bool saw_exit = false;
  while (child.read_line(line, std::chrono::seconds(5))) saw_exit |= line.find("\"event\":\"exit\"") != std::string::npos;
  CHECK(saw_exit);
  CHECK(wait_exit(child, std::chrono::seconds(5)) == 0);
  struct stat st {};
  CHECK(lstat(link.c_str(), &st) != 0);  // the symlink is gone
}

TEST_CASE("gaitlab-emu refuses an unknown robot with exit code 2") {
  Child child;
  REQUIRE(spawn_emu(child, {"--robot", "hexapod", "--pty", "/tmp/gaitlab-emu-unused"}));
  CHECK(wait_exit(child, std::chrono::seconds(10)) == 2);
}

TEST_CASE("gaitlab-emu refuses to overwrite a regular file at the pty path") {
  const std::string path = "/tmp/gaitlab-emu-file-" + std::to_string(getpid());
  { const int fd = open(path.c_str(), O_CREAT | O_WRONLY, 0644); REQUIRE(fd >= 0); close(fd); }
  Child child;
  REQUIRE(spawn_emu(child, {"--robot", "mega", "--pty", path}));
  CHECK(wait_exit(child, std::chrono::seconds(10)) != 0);
  struct stat st {};
  REQUIRE(lstat(path.c_str(), &st) == 0);
  CHECK(S_ISREG(st.st_mode));
  unlink(path.c_str());
}
