#pragma once
// runs/<id>/: config.json, log.jsonl (one JSON object per episode), checkpoints/, policy.json,
// curve.png. Every file that a crash could leave half-written is replaced atomically.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace gaitlab::host {

// Writes `text` to a temporary file beside `path`, flushes it to disk, then renames it over `path`:
// a reader (or a resume after a crash or Ctrl-C) sees the old file or the new one, never a torn one.
void atomic_write(const std::filesystem::path& path, const std::string& text);

// CleanRL's scheme: <task>__<learner>__<seed>__<unix time>.
std::string make_run_id(const std::string& task, const std::string& learner, uint64_t seed);

class RunDir {
 public:
  // Creates root/<id>; fails if it exists (a run is never silently overwritten).
  static RunDir create(const std::filesystem::path& root, const std::string& id);
  // Opens an existing run for --resume; fails, naming the path, if it is not one.
  static RunDir open(const std::filesystem::path& dir);

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path log_path() const { return dir_ / "log.jsonl"; }
  std::filesystem::path policy_path() const { return dir_ / "policy.json"; }
  std::filesystem::path curve_path() const { return dir_ / "curve.png"; }
  std::filesystem::path checkpoint_path() const { return dir_ / "checkpoints" / "latest.json"; }

  void write_config(const nlohmann::json& config) const;
  nlohmann::json read_config() const;
  // Appends one line and flushes it, so `tail -f log.jsonl` follows the run.
  void append_log(const nlohmann::json& line);
  void write_checkpoint(const nlohmann::json& state) const;
  std::optional<nlohmann::json> read_checkpoint() const;
  void write_policy(const nlohmann::json& policy) const;
  // Reads every line of log.jsonl (for resume and the curve); a torn last line is skipped.
  std::vector<nlohmann::json> read_log() const;

 private:
  explicit RunDir(std::filesystem::path dir);
  std::filesystem::path dir_;
  std::ofstream log_;
};

// Plots reward_window and episode_return against the episode index with gnuplot. Returns false (and
// leaves no half-written png) when gnuplot is missing or fails; `error` then says why.
bool plot_curve(const std::filesystem::path& log_jsonl, const std::filesystem::path& png,
                const std::string& title, std::string* error);

// Runs gnuplot on `commands` (everything after the terminal and output lines) into png, atomically:
// false, with the reason in `error`, when gnuplot is missing or fails.
bool render_gnuplot(const std::filesystem::path& png, const std::string& commands, std::string* error);

}  // namespace gaitlab::host
