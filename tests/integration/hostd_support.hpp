#pragma once
// What the tests that run hostd share: its run directories and log lines, and a gaitlab-emu of
// their own on a pty. Include after catch.hpp.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tests/integration/child_process.hpp"
#include "tests/integration/test_support.hpp"

namespace gaitlab::test {

inline std::vector<nlohmann::json> read_jsonl(const std::filesystem::path& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    try {
      lines.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::exception&) {
    }
  }
  return lines;
}

// The value of a "key: value" line of `hostd train`'s summary; empty when there is none.
inline std::string output_value(const std::string& out, const std::string& key) {
  const std::string marker = key + ": ";
  for (size_t at = 0; at < out.size();) {
    const size_t end = std::min(out.find('\n', at), out.size());
    if (out.compare(at, marker.size(), marker) == 0) return out.substr(at + marker.size(), end - at - marker.size());
    at = end + 1;
  }
  return "";
}

// The single run directory hostd created under `root`, once it exists.
inline std::optional<std::filesystem::path> run_dir_in(const std::filesystem::path& root) {
  if (!std::filesystem::exists(root)) return std::nullopt;
  for (const auto& e : std::filesystem::directory_iterator(root)) return e.path();
  return std::nullopt;
}

// Polls a file the child writes until it has `n` JSON lines.
inline bool wait_log_lines(const std::filesystem::path& root, size_t n, std::chrono::milliseconds timeout) {
  return eventually(
      [&] {
        const auto dir = run_dir_in(root);
        return dir && read_jsonl(*dir / "log.jsonl").size() >= n;
      },
      timeout);
}

struct Emulator {
  explicit Emulator(const std::filesystem::path& dir, int seed = 1)
      : pty(dir / "pty"),
        process({bin("gaitlab-emu"), "--robot", "mega", "--pty", pty.string(), "--seed", std::to_string(seed)}) {
    REQUIRE(process.wait_stdout_contains("\"listening\"", std::chrono::seconds(10)));
  }
  std::filesystem::path pty;
  ChildProcess process;
};

}  // namespace gaitlab::test
