#pragma once
// Reading a whole JSON file hostd was pointed at (a config, a policy, a run's config.json or
// checkpoint): every way it can be wrong is a ConfigError naming the file, with at most an excerpt of
// what was in it.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

// `what` names the file's role in the message: "config file", "policy", "checkpoint".
inline nlohmann::json read_json_file(const std::filesystem::path& path, const std::string& what) {
  const std::string name = what + " " + excerpt(path.string());
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(name + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(name + ": cannot be read (" + std::strerror(errno) + ")");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  if (in.bad()) throw ConfigError(name + ": cannot be read (" + std::strerror(errno) + ")");
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error for bad syntax, out_of_range for a number like 1e400; both quote the input.
    throw ConfigError(name + ": not valid JSON (" + excerpt(e.what(), 160) + ")");
  }
}

}  // namespace gaitlab::host
