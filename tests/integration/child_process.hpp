#pragma once
// A program under test: started with posix_spawn, stdout and stderr collected by reader threads,
// waited on with deadlines (never a bare sleep).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace gaitlab::test {

using namespace std::chrono_literals;

inline std::string bin(const std::string& name) { return std::string(GAITLAB_BIN_DIR) + "/" + name; }

class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> args) {
    int out[2], err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, err[1], STDERR_FILENO);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = ::posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    ::close(out[1]);
    ::close(err[1]);
    if (rc != 0) throw std::runtime_error("cannot spawn " + args[0]);
    readers_.emplace_back([this, fd = out[0]] { drain(fd, out_); });
    readers_.emplace_back([this, fd = err[0]] { drain(fd, err_); });
  }

  ~ChildProcess() {
    if (!exited_) {
      ::kill(pid_, SIGKILL);
      wait_exit(10s);
    }
    for (auto& t : readers_) t.join();
  }

  pid_t pid() const { return pid_; }
  void signal(int sig) { ::kill(pid_, sig); }

  // Exit code (or 128 + signal); nullopt when it did not exit in time.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exited_) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        // Its last words may still be in the pipes: wait for both readers to reach end of file.
        std::unique_lock lock(mutex_);
        if (!cv_.wait_until(lock, deadline, [&] { return pipes_open_ == 0; })) return std::nullopt;
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, 5ms);  // woken by output too; the exit itself is polled
    }
    return code_;
  }

  std::string out() const {
    std::lock_guard lock(mutex_);
    return out_;
  }
  std::string err() const {
    std::lock_guard lock(mutex_);
    return err_;
  }

  // Waits until `pred(stdout so far)` holds; false on timeout.
  bool wait_stdout(const std::function<bool(const std::string&)>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return pred(out_); });
  }
  bool wait_stdout_contains(const std::string& text, std::chrono::milliseconds timeout) {
    return wait_stdout([&](const std::string& s) { return s.find(text) != std::string::npos; }, timeout);
  }
  bool wait_stderr_contains(const std::string& text, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return err_.find(text) != std::string::npos; });
  }

 private:
  void drain(int fd, std::string& into) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) break;
      {
        std::lock_guard lock(mutex_);
        into.append(buf, static_cast<size_t>(n));
      }
      cv_.notify_all();
    }
    ::close(fd);
    {
      std::lock_guard lock(mutex_);
      --pipes_open_;
    }
    cv_.notify_all();
  }

  pid_t pid_ = -1;
  bool exited_ = false;
  int code_ = -1;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::string out_, err_;
  int pipes_open_ = 2;
  std::vector<std::thread> readers_;
};

}  // namespace gaitlab::test
