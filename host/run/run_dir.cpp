#include "host/run/run_dir.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

#include "host/config/config_error.hpp"
#include "host/config/json_file.hpp"
#include "host/learn/blob.hpp"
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

void write_all(int fd, const void* data, size_t size, const fs::path& path) {
  const auto* p = static_cast<const char*>(data);
  size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, p + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", path, errno);
    }
    done += static_cast<size_t>(n);
  }
}

void write_all(int fd, const std::string& text, const fs::path& path) { write_all(fd, text.data(), text.size(), path); }

void sync_directory(const fs::path& dir) {
  const Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) fail("cannot open directory", dir, errno);
  if (::fsync(fd.get()) != 0) fail("cannot flush directory", dir, errno);
}

// `pieces`, back to back, in `path`.tmp, on the disk; returns the temporary's path.
fs::path write_temp(const fs::path& path, const std::vector<SplitCheckpoint::Span>& pieces) {
  const fs::path tmp = path.string() + kTmp;
  Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (fd.get() < 0) fail("cannot write", tmp, errno);
  for (const auto& piece : pieces) write_all(fd.get(), piece.data, piece.size, tmp);
  if (::fsync(fd.get()) != 0) fail("cannot flush", tmp, errno);
  if (::close(fd.release()) != 0) fail("cannot flush", tmp, errno);
  return tmp;
}

fs::path write_temp(const fs::path& path, const std::string& text) {
  return write_temp(path, {{reinterpret_cast<const uint8_t*>(text.data()), text.size()}});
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

// ---------------------------------------------------------------------------------------------
// The checkpoint's sidecar: its binary values (replay records), out of the JSON
// ---------------------------------------------------------------------------------------------
//
// checkpoints/blobs-<generation>.bin, generation 000001, 000002, ... (one more than any sidecar in
// the directory), is:
//   bytes 0-7   "GLBLOBS1" (the format and its version)
//   bytes 8-    the checkpoint's binary values back to back, no padding, each where latest.json's
//               reference {"blob": {"offset": o, "bytes": n}} says (offsets from the start of the file)
// and latest.json names it: "blobs": {"file": "blobs-000042.bin", "bytes": <the file's length>,
// "fnv1a64": "<16 hex digits: FNV-1a 64 of the whole file>"}. A replay buffer's records are float32,
// little-endian, in the layout its "layout" field spells out.
//
// A save writes the sidecar under a name no checkpoint has used (to .tmp, fsync, rename, fsync the
// directory), then latest.json that names it (the same way), and only then deletes the older
// sidecars. A crash at any point leaves latest.json naming a sidecar that is whole and on disk: the
// old pair or the new one, plus at worst an unnamed sidecar, which the next open or save removes.
constexpr char kBlobMagic[] = "GLBLOBS1";
constexpr size_t kBlobHeader = sizeof kBlobMagic - 1;
constexpr const char* kBlobPrefix = "blobs-";
constexpr const char* kBlobSuffix = ".bin";

// The generation of a sidecar's file name, or nullopt when the name is not one.
std::optional<int64_t> blob_generation(const std::string& name) {
  const size_t prefix = std::strlen(kBlobPrefix);
  const size_t suffix = std::strlen(kBlobSuffix);
  if (name.size() <= prefix + suffix || !name.starts_with(kBlobPrefix) || !name.ends_with(kBlobSuffix)) return {};
  const std::string digits = name.substr(prefix, name.size() - prefix - suffix);
  if (digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) return {};
  return std::stoll(digits);
}

std::vector<fs::path> blob_files(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (blob_generation(e.path().filename().string())) files.push_back(e.path());
  }
  return files;
}

std::string blob_file_name(int64_t generation) {
  char name[48];
  std::snprintf(name, sizeof name, "%s%06lld%s", kBlobPrefix, static_cast<long long>(generation), kBlobSuffix);
  return name;
}

std::string hex64(uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

// Deletes every sidecar in `dir` but `keep` (none when empty). A failure leaves an unnamed file,
// which the next save retries.
void remove_blob_files_except(const fs::path& dir, const std::string& keep) {
  std::error_code ec;
  for (const auto& f : blob_files(dir)) {
    if (f.filename() != keep) fs::remove(f, ec);
  }
}

// The sidecar file name a checkpoint's JSON records, or "" when it records none.
std::string named_sidecar(const nlohmann::json& text) {
  if (!text.is_object()) return "";
  const auto blobs = text.find("blobs");
  if (blobs == text.end() || !blobs->is_object()) return "";
  const auto file = blobs->find("file");
  return file != blobs->end() && file->is_string() ? file->get<std::string>() : "";
}

// Opening a run: sidecars that latest.json does not name are a crash's (between a sidecar's rename
// and latest.json's, or before the old one's deletion) and go.
void remove_unnamed_sidecars(const fs::path& checkpoint) {
  if (blob_files(checkpoint.parent_path()).empty()) return;  // spares an older run's inline replay a parse
  std::string named;
  std::error_code ec;
  if (fs::exists(checkpoint, ec)) {
    try {
      named = named_sidecar(read_json_file(checkpoint, "checkpoint"));
    } catch (const ConfigError&) {
      return;  // an unreadable checkpoint: everything stays for whoever looks into it
    }
  }
  remove_blob_files_except(checkpoint.parent_path(), named);
}

// The sidecar `text` names, read, checked and joined back into it; nullopt when the file does not
// exist (a concurrent save may just have replaced it). Anything else wrong is a ConfigError naming
// the file.
std::optional<nlohmann::json> join_sidecar(nlohmann::json text, const fs::path& checkpoint) {
  const nlohmann::json record = text["blobs"];
  text.erase("blobs");
  const auto file = record.find("file");
  const auto bytes = record.find("bytes");
  const auto sum = record.find("fnv1a64");
  if (!record.is_object() || file == record.end() || !file->is_string() || !blob_generation(file->get<std::string>()) ||
      bytes == record.end() || !bytes->is_number_unsigned() || sum == record.end() || !sum->is_string()) {
    throw ConfigError("checkpoint " + checkpoint.string() + ": \"blobs\" " + excerpt(record.dump()) +
                      " is not {\"file\": \"blobs-<n>.bin\", \"bytes\": <n>, \"fnv1a64\": \"<hex>\"}");
  }
  const fs::path path = checkpoint.parent_path() / file->get<std::string>();
  const std::string name = "checkpoint sidecar " + path.string();
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    if (errno == ENOENT) return std::nullopt;
    throw ConfigError(name + ": cannot be read (" + std::strerror(errno) + ")");
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw ConfigError(name + ": cannot be read (" + std::strerror(errno) + ")");
  const uint64_t expected = bytes->get<uint64_t>();
  if (static_cast<uint64_t>(st.st_size) != expected) {
    throw ConfigError(name + " holds " + std::to_string(st.st_size) + " bytes, " + checkpoint.filename().string() +
                      " records " + std::to_string(expected) + " (truncated, or not this checkpoint's)");
  }
  const auto size = static_cast<size_t>(expected);
  const auto data = std::make_unique_for_overwrite<uint8_t[]>(size);  // tens of MB: no zeroing first
  for (size_t done = 0; done < size;) {
    const ssize_t n = ::read(fd.get(), data.get() + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw ConfigError(name + ": cannot be read (" + (n < 0 ? std::strerror(errno) : "short read") + ")");
    done += static_cast<size_t>(n);
  }
  const std::string actual = hex64(fnv1a64(data.get(), size));
  if (actual != sum->get<std::string>()) {
    throw ConfigError(name + ": checksum fnv1a64 " + actual + ", " + checkpoint.filename().string() + " records " +
                      excerpt(sum->get<std::string>()) + " (corrupt, or not this checkpoint's)");
  }
  if (size < kBlobHeader || std::memcmp(data.get(), kBlobMagic, kBlobHeader) != 0) {
    throw ConfigError(name + ": does not start with " + kBlobMagic);
  }
  return join_blobs(std::move(text), data.get(), size, path.string());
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
  std::string missing;  // the sidecar the previous attempt found missing
  for (;;) {
    if (!fs::exists(path, ec)) return std::nullopt;
    nlohmann::json text = read_json_file(path, "checkpoint");
    if (!text.is_object() || !text.contains("blobs")) return text;  // no binary values, or written before sidecars
    const std::string named = named_sidecar(text);
    if (auto joined = join_sidecar(std::move(text), path)) return joined;
    // --init-from reads a run that may be training: its save can replace the pair between our two
    // reads. Missing twice under the same name, the sidecar is truly gone.
    if (named == missing) {
      throw ConfigError("checkpoint " + path.string() + " names " + named + ", which is missing from " +
                        path.parent_path().string());
    }
    missing = named;
  }
}

RunDir RunDir::open(const fs::path& dir) {
  require_run(dir);
  Fd lock = lock_run(dir);
  // Only a writer holding the lock creates temporaries, and none holds it now: these are a kill's.
  remove_stale_temporaries(dir);
  remove_stale_temporaries(dir / "checkpoints");
  remove_unnamed_sidecars(RunDir::checkpoint_path_of(dir));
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

void RunDir::write_checkpoint(const nlohmann::json& state, const nlohmann::json& stamp) const {
  write_checkpoint_files(state, nullptr, stamp);
}

std::optional<nlohmann::json> RunDir::read_checkpoint() const { return read_run_checkpoint(dir_); }

void RunDir::write_policy(const nlohmann::json& policy) const {
  atomic_write(policy_path(), policy.dump(2) + "\n");
}

void RunDir::write_checkpoint_and_policy(const nlohmann::json& state, const nlohmann::json& policy,
                                         const nlohmann::json& stamp) const {
  write_checkpoint_files(state, &policy, stamp);
}

// The sidecar first, under a fresh name, renamed and its directory flushed before latest.json can
// name it; the older sidecars last, once the new latest.json is on disk (the format and the crash
// cases are above join_sidecar).
void RunDir::write_checkpoint_files(const nlohmann::json& state, const nlohmann::json* policy,
                                    const nlohmann::json& stamp) const {
  const fs::path dir = checkpoint_path().parent_path();
  SplitCheckpoint split = split_blobs(state, kBlobHeader);
  if (split.text.is_object()) split.text.update(stamp);
  std::string sidecar;
  if (!split.blobs.empty()) {
    int64_t generation = 0;
    for (const auto& f : blob_files(dir)) generation = std::max(generation, *blob_generation(f.filename().string()));
    sidecar = blob_file_name(generation + 1);
    std::vector<SplitCheckpoint::Span> pieces{{reinterpret_cast<const uint8_t*>(kBlobMagic), kBlobHeader}};
    pieces.insert(pieces.end(), split.blobs.begin(), split.blobs.end());
    uint64_t sum = kFnv1a64Init;
    for (const auto& p : pieces) sum = fnv1a64(p.data, p.size, sum);
    rename_over(write_temp(dir / sidecar, pieces), dir / sidecar);
    sync_directory(dir);  // else a power cut could keep latest.json's rename below and lose this one
    split.text["blobs"] = {{"file", sidecar}, {"bytes", split.bytes}, {"fnv1a64", hex64(sum)}};
  }
  fs::path policy_tmp;
  try {
    const fs::path checkpoint_tmp = write_temp(checkpoint_path(), split.text.dump() + "\n");
    if (policy) policy_tmp = write_temp(policy_path(), policy->dump(2) + "\n");
    rename_over(checkpoint_tmp, checkpoint_path());
  } catch (...) {
    // A full disk: the previous pair stands, and nothing names the new sidecar, which would only hold
    // the space the disk lacks.
    std::error_code ec;
    if (!sidecar.empty()) fs::remove(dir / sidecar, ec);
    throw;
  }
  if (policy) rename_over(policy_tmp, policy_path());
  sync_directory(dir);
  if (policy) sync_directory(dir_);
  remove_blob_files_except(dir, sidecar);
}

std::vector<nlohmann::json> RunDir::read_log() const { return read_jsonl(log_path()); }

std::vector<nlohmann::json> read_jsonl(const fs::path& path) {
  std::vector<nlohmann::json> lines;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return lines;  // a device (say /dev/full) never ends
  std::ifstream in(path);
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
  int points = 0;
  {
    std::ifstream in(log_jsonl);
    std::ofstream out(table);
    std::string line;
    while (std::getline(in, line)) {
      try {
        const auto j = nlohmann::json::parse(line);
        out << j.value("episode", 0) << ' ' << j.value("reward_window", 0.0) << ' '
            << logged_return(j, 0.0) << '\n';
        ++points;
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
  if (points == 0) {
    // gnuplot would fail on an empty table and the message would blame gnuplot.
    std::error_code ec;
    fs::remove(table, ec);
    if (error) *error = "no episode finished yet, nothing to plot";
    return false;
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

bool render_gnuplot(const fs::path& png, const std::string& commands, std::string* error, int width, int height) {
  const fs::path tmp_png = png.string() + kTmp;
  const std::string script = "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
                             " noenhanced\n"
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
