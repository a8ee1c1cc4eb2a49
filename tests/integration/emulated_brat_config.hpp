#pragma once
// brat.json for a brat-node that drives gaitlab-emu's emulated SSC-32: the default wiring with a
// reply timeout that a loaded test machine can keep. The emulator is an ordinary process sharing two
// cores with the rest of the suite, not a controller that answers within a few milliseconds, and a
// late answer is a FAULT controller_silent that fails whatever the test was checking.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace gaitlab::test {

inline std::filesystem::path write_emulated_brat_config(const std::filesystem::path& dir) {
  std::ifstream in(GAITLAB_SOURCE_DIR "/firmware/pi/brat.json");
  if (!in) throw std::runtime_error("cannot read " GAITLAB_SOURCE_DIR "/firmware/pi/brat.json");
  nlohmann::json config = nlohmann::json::parse(in);
  config["ssc32"]["reply_timeout_ms"] = 1000;
  const std::filesystem::path path = dir / "brat.json";
  std::ofstream(path) << config.dump(2);
  return path;
}

}  // namespace gaitlab::test
