#include "host/run/run_dir.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "host/config/config_error.hpp"
#include "host/config/json_file.hpp"
#include "host/run/log_keys.hpp"

namespace gaitlab::host {

namespace fs = std::filesystem;

namespace {

// Every temporary file a run directory ever holds ends in this, so that opening a run can remove
// what a kill -9 left behind without knowing which write it interrupted.
constexpr const char* kTmp = ".tmp";

[[noreturn]] void fail(const std::string& what, const fs::path& path, int err) {
  throw std::runtime_error(what + " " + path.string() + ": " + std::strerror(err));
}

void write_all(int fd, const std::string& text, const fs::path& path) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", path, errno);
    }
    done += static_cast<size_t>(n);
  }
}

void sync_directory(const fs::path& dir) {
  const Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) fail("cannot open directory", dir, errno);
  if (::fsync(fd.get()) != 0) fail("cannot flush directory", dir, errno);
}

// `text` in `path`.tmp, on the disk; returns the temporary's path.
fs::path write_temp(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + kTmp;
  Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (fd.get() < 0) fail("cannot write", tmp, errno);
  write_all(fd.get(), text, tmp);
  if (::fsync(fd.get()) != 0) fail("cannot flush", tmp, errno);
  if (::close(fd.release()) != 0) fail("cannot flush", tmp, errno);
  return tmp;
}

void rename_over(const fs::path& tmp, const fs::path& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             std::strerror(errno));
  }
}

void remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() > std::strlen(kTmp) && name.ends_with(kTmp)) fs::remove(e.path(), ec);
  }
}

// Takes the run's lock, or names the process that holds it.
Fd lock_run(const fs::path& dir) {
  const fs::path path = dir / "lock";
  Fd fd(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644));
  if (fd.get() < 0) fail("cannot open", path, errno);
  if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) fail("cannot lock", path, errno);
    char buf[32] = {};
    const ssize_t n = ::pread(fd.get(), buf, sizeof buf - 1, 0);
    std::string holder = n > 0 ? std::string(buf, static_cast<size_t>(n)) : "?";
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    throw ConfigError("run directory " + dir.string() + " is in use by another hostd (pid " + holder +
                      "; its lock is " + path.string() + ")");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd.get(), 0) != 0) fail("cannot write", path, errno);
  if (::pwrite(fd.get(), pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    fail("cannot write", path, errno);
  }
  return fd;
}

}  // namespace

Fd& Fd::operator=(Fd&& other) noexcept {
  if (this != &other) {
    reset();
    fd_ = other.release();
  }
  return *this;
}

void Fd::reset() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void atomic_write(const fs::path& path, const std::string& text) {
  rename_over(write_temp(path, text), path);
  sync_directory(path.parent_path().empty() ? fs::path(".") : path.parent_path());
}

std::string make_run_id(const std::string& task, const std::string& learner, uint64_t seed) {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const auto secs = std::chrono::duration_cast<std::chrono::seconds>(now).count();
  return task + "__" + learner + "__" + std::to_string(seed) + "__" + std::to_string(secs);
}

RunDir::RunDir(fs::path dir, Fd lock) : dir_(std::move(dir)), lock_(std::move(lock)) {
  std::error_code ec;
  fs::create_directories(dir_ / "checkpoints", ec);
  if (ec) throw std::runtime_error("cannot create " + (dir_ / "checkpoints").string() + ": " + ec.message());
  open_log();
  log_lines_ = static_cast<int64_t>(read_log().size());
}

void RunDir::open_log() {
  log_ = Fd(::open(log_path().c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644));
  if (log_.get() < 0) fail("cannot open", log_path(), errno);
}

RunDir RunDir::create(const fs::path& root, const std::string& id) {
  std::error_code ec;
  if (fs::exists(root, ec) && !fs::is_directory(root, ec)) {
    throw ConfigError("--run-dir " + excerpt(root.string()) + " is not a directory");
  }
  fs::create_directories(root, ec);
  if (ec) throw ConfigError("--run-dir " + excerpt(root.string()) + ": cannot be created (" + ec.message() + ")");
  // mkdir is the arbiter: of two hostds starting in the same second, each gets a directory of its own.
  for (int n = 1;; ++n) {
    const fs::path dir = root / (n == 1 ? id : id + "-" + std::to_string(n));
    if (::mkdir(dir.c_str(), 0755) == 0) return RunDir(dir, lock_run(dir));
    if (errno != EEXIST) fail("cannot create run directory", dir, errno);
  }
}

namespace {
void require_run(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / "config.json", ec)) {
    throw ConfigError(excerpt(dir.string()) + " is not a run directory (no config.json)");
  }
}
}  // namespace

nlohmann::json read_run_config(const fs::path& dir) {
  require_run(dir);
  return read_json_file(dir / "config.json", "run config");
}

std::optional<nlohmann::json> read_run_checkpoint(const fs::path& dir) {
  std::error_code ec;
  const fs::path path = RunDir::checkpoint_path_of(dir);
  if (!fs::exists(path, ec)) return std::nullopt;
  return read_json_file(path, "checkpoint");
}

RunDir RunDir::open(const fs::path& dir) {
  require_run(dir);
  Fd lock = lock_run(dir);
  // Only a writer holding the lock creates temporaries, and none holds it now: these are a kill's.
  remove_stale_temporaries(dir);
  remove_stale_temporaries(dir / "checkpoints");
  return RunDir(dir, std::move(lock));
}

void RunDir::write_config(const nlohmann::json& config) const {
  atomic_write(dir_ / "config.json", config.dump(2) + "\n");
}

nlohmann::json RunDir::read_config() const { return read_run_config(dir_); }

void RunDir::append_log(const nlohmann::json& line) {
  // One write() per line: O_APPEND keeps it whole against `tail -f`, and a short or failed write is
  // an error here, not a line quietly missing at the end of the run.
  write_all(log_.get(), line.dump() + "\n", log_path());
  ++log_lines_;
}

void RunDir::rollback_log(std::optional<int64_t> keep) {
  std::vector<nlohmann::json> lines = read_log();
  if (keep && *keep >= 0 && static_cast<size_t>(*keep) < lines.size()) lines.resize(static_cast<size_t>(*keep));
  std::string text;
  for (const auto& l : lines) text += l.dump() + "\n";
  atomic_write(log_path(), text);
  open_log();  // the old descriptor points at the file the rename replaced
  log_lines_ = static_cast<int64_t>(lines.size());
}

void RunDir::write_checkpoint(const nlohmann::json& state) const {
  atomic_write(checkpoint_path(), state.dump() + "\n");
}

std::optional<nlohmann::json> RunDir::read_checkpoint() const { return read_run_checkpoint(dir_); }

void RunDir::write_policy(const nlohmann::json& policy) const {
  atomic_write(policy_path(), policy.dump(2) + "\n");
}

void RunDir::write_checkpoint_and_policy(const nlohmann::json& state, const nlohmann::json& policy) const {
  const fs::path checkpoint_tmp = write_temp(checkpoint_path(), state.dump() + "\n");
  const fs::path policy_tmp = write_temp(policy_path(), policy.dump(2) + "\n");
  rename_over(checkpoint_tmp, checkpoint_path());
  rename_over(policy_tmp, policy_path());
  sync_directory(checkpoint_path().parent_path());
  sync_directory(dir_);
}

std::vector<nlohmann::json> RunDir::read_log() const {
  std::vector<nlohmann::json> lines;
  std::error_code ec;
  if (!fs::is_regular_file(log_path(), ec)) return lines;  // a device (say /dev/full) never ends
  std::ifstream in(log_path());
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      lines.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::parse_error&) {
      // A kill mid-append can tear only the last line; everything before it is intact.
    }
  }
  return lines;
}

void RunDir::discard() {
  log_.reset();
  std::error_code ec;
  fs::remove_all(dir_, ec);
  lock_.reset();
}

bool plot_curve(const fs::path& log_jsonl, const fs::path& png, const std::string& title,
                std::string* error) {
  // gnuplot reads a plain table; the jsonl log stays the one source of truth.
  const fs::path table = png.string() + ".dat" + kTmp;
  {
    std::ifstream in(log_jsonl);
    std::ofstream out(table);
    std::string line;
    while (std::getline(in, line)) {
      try {
        const auto j = nlohmann::json::parse(line);
        out << j.value("episode", 0) << ' ' << j.value("reward_window", 0.0) << ' '
            << logged_return(j, 0.0) << '\n';
      } catch (const nlohmann::json::exception&) {
      }
    }
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(table, ec);
      throw std::runtime_error("cannot write " + table.string() + " (is the disk full?)");
    }
  }
  const std::string plot =
      "set title " + gnuplot_quoted(title) + "\n"
      "set xlabel 'episode'\nset ylabel 'reward window (mean of last rewards)'\n"
      "set y2label 'episode return'\nset y2tics\nset grid\nset key bottom right\n"
      "plot " + gnuplot_quoted(table.string()) + " using 1:2 with lines lw 2 title 'reward window', "
      "'' using 1:3 axes x1y2 with points pt 7 ps 0.4 title 'episode return'\n";
  const bool ok = render_gnuplot(png, plot, error);
  std::error_code ec;
  fs::remove(table, ec);
  return ok;
}

namespace {

// Runs `argv` (found on PATH) with its stdout and stderr into `output`; its wait status, or -1 when
// it could not start. An argv, not a shell line: a run directory's name is data, never a command.
int run_capturing_output(const std::vector<std::string>& argv, std::string& output) {
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  char buf[256];
  for (ssize_t n; (n = ::read(pipe_fds[0], buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR);) {
    if (n > 0) output.append(buf, static_cast<size_t>(n));
  }
  ::close(pipe_fds[0]);
  if (spawned != 0) {
    output = argv[0] + ": " + std::strerror(spawned);
    return -1;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return status;
}

}  // namespace

std::string gnuplot_quoted(const std::string& text) {
  // Inside gnuplot's single quotes nothing is special but the quote itself, written twice.
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + "'";
}

bool render_gnuplot(const fs::path& png, const std::string& commands, std::string* error) {
  const fs::path tmp_png = png.string() + kTmp;
  const std::string script = "set terminal pngcairo size 900,500 noenhanced\n"
                             "set output " + gnuplot_quoted(tmp_png.string()) + "\n" + commands;
  const fs::path script_path = png.string() + ".gp" + kTmp;
  std::error_code ec;
  try {
    const Fd fd(::open(script_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (fd.get() < 0) fail("cannot write", script_path, errno);
    write_all(fd.get(), script, script_path);
  } catch (...) {
    fs::remove(script_path, ec);
    throw;
  }
  std::string output;
  const int status = run_capturing_output({"gnuplot", script_path.string()}, output);
  fs::remove(script_path, ec);
  if (status != 0 || !fs::exists(tmp_png)) {
    fs::remove(tmp_png, ec);
    if (error) *error = "gnuplot failed (is gnuplot installed? tools/install-deps): " + output;
    return false;
  }
  fs::rename(tmp_png, png, ec);
  if (ec) {
    if (error) *error = "cannot rename the plot into " + png.string() + ": " + ec.message();
    return false;
  }
  return true;
}

}  // namespace gaitlab::host
