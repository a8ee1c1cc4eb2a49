#include "host/app/brat_backends.hpp"

#include <unistd.h>

#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace gaitlab::host {

// EmulatorWalkOracle: emulator_wired.cpp (emulator_absent.cpp in the Pi build).

WalkTruth TruthFileOracle::truth() {
  std::ifstream in(path_);
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  try {
    const auto j = nlohmann::json::parse(last);
    return WalkTruth{j.at("distance").get<double>(), j.at("fallen").get<bool>()};
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("truth file " + path_.string() + ": no readable ground truth (" + e.what() + ")");
  }
}

std::string TerminalOperator::read_line() {
  std::string s;
  for (int c; (c = std::fgetc(in_)) != EOF && c != '\n';) s.push_back(static_cast<char>(c));
  return s;
}

void TerminalOperator::stand_up(int episode) {
  std::fprintf(out_, "\nhostd: episode %d: stand the BRAT up on its feet, then press Enter ", episode + 1);
  std::fflush(out_);
  read_line();
}

std::optional<double> TerminalOperator::distance_walked(int episode) {
  if (!ask_distance_) return std::nullopt;
  for (;;) {
    std::fprintf(out_, "\nhostd: episode %d: distance walked forward in metres (Enter: not measured): ", episode + 1);
    std::fflush(out_);
    const std::string s = read_line();
    if (s.empty()) return std::nullopt;
    try {
      size_t used = 0;
      const double d = std::stod(s, &used);
      if (used == s.size()) return d;
    } catch (const std::exception&) {
    }
    std::fprintf(out_, "hostd: \"%s\" is not a number of metres\n", s.c_str());
  }
}

BratWalkBackends::BratWalkBackends(const Connection& conn, bool ask_distance,
                                   const std::optional<std::filesystem::path>& truth_file) {
  if (conn.in_process) {
    oracle_ = std::make_unique<EmulatorWalkOracle>(*conn.in_process);
  } else if (truth_file) {
    oracle_ = std::make_unique<TruthFileOracle>(*truth_file);
  } else if (::isatty(STDIN_FILENO)) {
    operator_ = std::make_unique<TerminalOperator>(stdin, stderr, ask_distance);
  }
}

EnvFactory BratWalkBackends::factory(Robot& robot, const BratWalkConfig& config) {
  return [this, &robot, config](uint64_t seed) -> std::unique_ptr<Env> {
    return std::make_unique<BratWalkTask>(robot, config, oracle_.get(), operator_.get(), seed);
  };
}

}  // namespace gaitlab::host
