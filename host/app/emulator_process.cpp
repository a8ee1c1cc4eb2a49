#include "host/app/emulator_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "host/config/config_error.hpp"
#include "host/run/run_context.hpp"

namespace gaitlab::host {

namespace fs = std::filesystem;

fs::path bin_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

namespace {

constexpr const char* kEmuDirPrefix = "gaitlab-emu-";

// The pid in "gaitlab-emu-<pid>-XXXXXX", or 0 for a name without one (made by an older hostd).
pid_t pid_in_name(const std::string& name) {
  const std::string rest = name.substr(std::strlen(kEmuDirPrefix));
  const size_t dash = rest.find('-');
  if (dash == std::string::npos || dash == 0 || rest.find_first_not_of("0123456789") != dash) return 0;
  return static_cast<pid_t>(std::stol(rest.substr(0, dash)));
}

// Nothing in it but what a dead emulator leaves: its pty symlink, dangling.
bool holds_nothing(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_symlink(ec) || fs::exists(e.path(), ec)) return false;
  }
  return !ec;
}

}  // namespace

void remove_stale_emulator_dirs(const fs::path& tmp) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(tmp, ec)) {
    const std::string name = e.path().filename().string();
    struct stat st {};
    if (name.rfind(kEmuDirPrefix, 0) != 0 || ::lstat(e.path().c_str(), &st) != 0 || !S_ISDIR(st.st_mode) ||
        st.st_uid != ::getuid()) {
      continue;
    }
    const pid_t owner = pid_in_name(name);
    if (owner > 0 && (::kill(owner, 0) == 0 || errno != ESRCH)) continue;  // its hostd still runs
    // A folder named with a dead hostd's pid is that hostd's alone (its pty link, a temporary events
    // log); one from before pids were in the names goes only when nothing is in it.
    if (owner > 0 || holds_nothing(e.path())) fs::remove_all(e.path(), ec);
  }
}

EmulatorProcess::EmulatorProcess(const EmulatorProcessOptions& options) {
  const fs::path emu = bin_dir() / "gaitlab-emu";
  if (!fs::exists(emu)) {
    throw std::runtime_error("cannot start the emulator: " + emu.string() +
                             " does not exist (build it: cmake --build --preset default)");
  }
  // A hostd killed with -9 never ran its destructor: its folder goes now.
  remove_stale_emulator_dirs("/tmp");
  std::string tmpl = "/tmp/" + std::string(kEmuDirPrefix) + std::to_string(::getpid()) + "-XXXXXX";
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  dir_ = tmpl;
  port_ = dir_ / "pty";
  events_log_ = options.events_log.empty() ? dir_ / "events.jsonl" : options.events_log;

  // The events go to a file, not a pipe: a pipe nobody drains would block the emulator once full.
  // Appended: a resumed run's emulator.jsonl keeps the events of its earlier sessions.
  const int log_fd = ::open(events_log_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    const int err = errno;
    std::error_code ec;
    fs::remove_all(dir_, ec);
    throw std::runtime_error("cannot create " + events_log_.string() + ": " + std::strerror(err));
  }
  const off_t events_start = ::lseek(log_fd, 0, SEEK_END);
  std::vector<std::string> args = {emu.string(), "--robot", options.robot, "--pty", port_.string(),
                                    "--seed", std::to_string(options.seed)};
  if (options.realtime) args.push_back("--realtime");
  if (options.pushes) args.push_back("--pushes");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) {
    const int err = errno;
    ::close(log_fd);
    std::error_code ec;
    fs::remove_all(dir_, ec);
    throw std::runtime_error(std::string("fork: ") + std::strerror(err));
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

  try {
    wait_listening(emu, events_start);
  } catch (...) {
    if (pid_ > 0) ::kill(pid_, SIGKILL);  // it did not answer as it should: no grace
    stop();
    throw;
  }
}

void EmulatorProcess::wait_listening(const fs::path& emu, off_t events_start) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    // Only this session's events: an appended log holds earlier sessions' "listening" too.
    std::ifstream in(events_log_);
    in.seekg(events_start);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    size_t at = 0;
    for (size_t end; (end = text.find('\n', at)) != std::string::npos; at = end + 1) {
      try {
        if (nlohmann::json::parse(text.substr(at, end - at)).value("event", "") == "listening") return;
      } catch (const nlohmann::json::exception&) {
      }
    }
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error(emu.string() + " exited before listening: " + excerpt(text, 400));
    }
    if (stop_requested().load()) throw Interrupted("interrupted while starting " + emu.string());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a file the child writes
  }
  throw std::runtime_error(emu.string() + " did not report listening within 10 s (events in " +
                           events_log_.string() + ")");
}

EmulatorProcess::~EmulatorProcess() { stop(); }

void EmulatorProcess::stop() noexcept {
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  pid_ = -1;
  std::error_code ec;
  fs::remove(port_, ec);
  fs::remove_all(dir_, ec);
}

}  // namespace gaitlab::host
