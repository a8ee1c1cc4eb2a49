#pragma once
// runs/<id>/: config.json, log.jsonl (one JSON object per episode), checkpoints/ (latest.json and the
// binary sidecar it names, blobs-<generation>.bin, holding its replay buffer: format in run_dir.cpp),
// policy.json, curve.png, lock. Every file that a crash could leave half-written is replaced
// atomically; every write is checked, so a full disk stops the run with a message instead of losing
// lines.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace gaitlab::host {

// Writes `text` to `path`.tmp, flushes it to disk, renames it over `path` and flushes the directory:
// a reader (or a resume after a crash or Ctrl-C) sees the old file or the new one, never a torn one,
// and a crash right after cannot undo the rename. Throws std::runtime_error naming the file.
void atomic_write(const std::filesystem::path& path, const std::string& text);

// CleanRL's scheme: <task>__<learner>__<seed>__<unix time>.
std::string make_run_id(const std::string& task, const std::string& learner, uint64_t seed);

// An open file descriptor, closed once.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  Fd(Fd&& other) noexcept : fd_(other.release()) {}
  Fd& operator=(Fd&& other) noexcept;
  ~Fd() { reset(); }
  int get() const { return fd_; }
  int release() noexcept {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void reset() noexcept;

 private:
  int fd_ = -1;
};

// A run's config.json and latest checkpoint, read without opening the run for writing (--init-from
// reads a run that may still be training). Throw ConfigError naming the path when it is not a run or
// a file is not valid JSON. The checkpoint comes back whole: the binary values its sidecar holds are
// JSON binary values again, after the sidecar's size and checksum matched what latest.json records
// (a ConfigError naming the sidecar when they do not, or when it is missing). A checkpoint written
// before sidecars, its replay inline as base64, reads as it always did.
nlohmann::json read_run_config(const std::filesystem::path& dir);
std::optional<nlohmann::json> read_run_checkpoint(const std::filesystem::path& dir);

class RunDir {
 public:
  // Creates root/<id>, or root/<id>-2, -3, ... when that is taken (ids have a one-second clock): a run
  // is never overwritten. Throws ConfigError when root is not a directory.
  static RunDir create(const std::filesystem::path& root, const std::string& id);
  // Opens an existing run for --resume and removes the temporary files a kill left behind. Throws
  // ConfigError, naming the path, when it is not a run or another process holds it.
  static RunDir open(const std::filesystem::path& dir);

  RunDir(RunDir&&) = default;
  RunDir& operator=(RunDir&&) = default;

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path log_path() const { return dir_ / "log.jsonl"; }
  std::filesystem::path policy_path() const { return dir_ / "policy.json"; }
  std::filesystem::path curve_path() const { return dir_ / "curve.png"; }
  std::filesystem::path checkpoint_path() const { return checkpoint_path_of(dir_); }
  static std::filesystem::path checkpoint_path_of(const std::filesystem::path& dir) {
    return dir / "checkpoints" / "latest.json";
  }
  std::filesystem::path lock_path() const { return dir_ / "lock"; }

  void write_config(const nlohmann::json& config) const;
  nlohmann::json read_config() const;
  // Appends one line, so `tail -f log.jsonl` follows the run. Throws std::runtime_error naming the
  // file and the error when the line does not reach it whole.
  void append_log(const nlohmann::json& line);
  // Lines log.jsonl holds: those found when the run was opened, plus those appended since.
  int64_t log_lines() const { return log_lines_; }
  // Keeps the first `keep` lines of log.jsonl (all when nullopt) and drops the rest with any torn
  // line: a resume continues the log from its checkpoint, not from where the crash happened.
  void rollback_log(std::optional<int64_t> keep);
  // JSON binary values in `state` (a replay buffer's records) go into a new sidecar, the rest into
  // latest.json, which names the sidecar; a crash at any moment leaves the old pair or the new one.
  // `stamp`'s fields join latest.json's top level (RunContext's "log_lines") without a copy of a
  // state that may hold tens of MB.
  void write_checkpoint(const nlohmann::json& state, const nlohmann::json& stamp = nlohmann::json::object()) const;
  std::optional<nlohmann::json> read_checkpoint() const;
  void write_policy(const nlohmann::json& policy) const;
  // The checkpoint and policy.json as a pair: both written and flushed before either is renamed, so
  // a failed write (a full disk) leaves the previous pair, which matched as well.
  void write_checkpoint_and_policy(const nlohmann::json& state, const nlohmann::json& policy,
                                   const nlohmann::json& stamp = nlohmann::json::object()) const;
  // Reads every line of log.jsonl (for resume and the curve); a torn last line is skipped.
  std::vector<nlohmann::json> read_log() const;
  // Removes the whole directory: a run that failed before its first episode leaves nothing behind.
  void discard();

 private:
  RunDir(std::filesystem::path dir, Fd lock);
  void open_log();
  void write_checkpoint_files(const nlohmann::json& state, const nlohmann::json* policy,
                              const nlohmann::json& stamp) const;

  std::filesystem::path dir_;
  Fd lock_;  // flock'ed while this process writes the run
  Fd log_;
  int64_t log_lines_ = 0;
};

// Every line of a log.jsonl (empty when the file is missing or not a regular file); a torn last
// line, as a kill mid-append leaves, is skipped.
std::vector<nlohmann::json> read_jsonl(const std::filesystem::path& path);

// Plots reward_window and the episodic return against the episode index with gnuplot. Returns false (and
// leaves no half-written png) when no episode is logged yet or gnuplot is missing or fails; `error`
// then says why. Throws std::runtime_error when the table gnuplot reads cannot be written.
bool plot_curve(const std::filesystem::path& log_jsonl, const std::filesystem::path& png,
                const std::string& title, std::string* error);

// `text` as a gnuplot string literal, quotes included: a run's name or path may hold a quote.
std::string gnuplot_quoted(const std::string& text);

// Runs gnuplot on `commands` (everything after the terminal and output lines) into a width x height
// png, atomically: false, with the reason in `error`, when gnuplot is missing or fails.
bool render_gnuplot(const std::filesystem::path& png, const std::string& commands, std::string* error,
                    int width = 900, int height = 500);

}  // namespace gaitlab::host
