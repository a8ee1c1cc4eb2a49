#include "host/app/emulator_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

namespace gaitlab::host {

namespace fs = std::filesystem;

fs::path bin_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

EmulatorProcess::EmulatorProcess(const EmulatorProcessOptions& options) {
  const fs::path emu = bin_dir() / "gaitlab-emu";
  if (!fs::exists(emu)) {
    throw std::runtime_error("cannot start the emulator: " + emu.string() +
                             " does not exist (build it: cmake --build --preset default)");
  }
  char tmpl[] = "/tmp/gaitlab-emu-XXXXXX";
  if (!::mkdtemp(tmpl)) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  dir_ = tmpl;
  port_ = dir_ / "pty";
  events_log_ = options.events_log.empty() ? dir_ / "events.jsonl" : options.events_log;

  // The events go to a file, not a pipe: a pipe nobody drains would block the emulator once full.
  const int log_fd = ::open(events_log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    throw std::runtime_error("cannot create " + events_log_.string() + ": " + std::strerror(errno));
  }
  std::vector<std::string> args = {emu.string(), "--robot", options.robot, "--pty", port_.string(),
                                    "--seed", std::to_string(options.seed)};
  if (options.realtime) args.push_back("--realtime");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) {
    ::close(log_fd);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid_ == 0) {
    // The emulator must not outlive a hostd that is killed: its pty would linger with no reader.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);
    ::dup2(log_fd, STDOUT_FILENO);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(log_fd);

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::string text;
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream in(events_log_);
    std::string line;
    while (std::getline(in, line)) {
      try {
        if (nlohmann::json::parse(line).value("event", "") == "listening") return;
      } catch (const nlohmann::json::exception&) {
      }
    }
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      std::ifstream again(events_log_);
      text.assign(std::istreambuf_iterator<char>(again), {});
      throw std::runtime_error(emu.string() + " exited before listening: " + text);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a file the child writes
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
  pid_ = -1;
  throw std::runtime_error(emu.string() + " did not report listening within 10 s (events in " +
                           events_log_.string() + ")");
}

EmulatorProcess::~EmulatorProcess() {
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  std::error_code ec;
  fs::remove(port_, ec);
  fs::remove_all(dir_, ec);
}

}  // namespace gaitlab::host
