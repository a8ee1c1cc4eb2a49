#pragma once
// Where brat-walk's ground truth and stand-ups come from, per backend: the in-process emulator
// (truth and reset straight from the model), the device rig's --truth file (truth only: it cannot
// stand the robot up), and the operator at hostd's terminal beside the real robot.
#include <cstdio>
#include <filesystem>
#include <string>

#include <memory>
#include <optional>

#include "host/app/connect.hpp"
#include "host/app/inprocess_transport.hpp"
#include "host/env/brat_walk.hpp"

namespace gaitlab::host {

class EmulatorWalkOracle final : public WalkOracle {
 public:
  explicit EmulatorWalkOracle(EmulatorAccess& emulator) : emulator_(emulator) {}
  WalkTruth truth() override;
  void reset_world(uint64_t seed) override;

 private:
  EmulatorAccess& emulator_;
};

// The last line of a JSON-lines truth file (gaitlab-emu --truth). reset_world() does nothing: the
// device rig runs in real time and cannot be reset from here, so only the first episode starts
// standing. Throws std::runtime_error naming the file when it has no readable line.
class TruthFileOracle final : public WalkOracle {
 public:
  explicit TruthFileOracle(std::filesystem::path path) : path_(std::move(path)) {}
  WalkTruth truth() override;
  void reset_world(uint64_t seed) override { (void)seed; }

 private:
  std::filesystem::path path_;
};

// Asks on the terminal: "stand the robot up, press Enter" before each episode, and the distance
// walked (m, empty = not measured) after it.
class TerminalOperator final : public WalkOperator {
 public:
  TerminalOperator(FILE* in, FILE* out, bool ask_distance) : in_(in), out_(out), ask_distance_(ask_distance) {}
  void stand_up(int episode) override;
  std::optional<double> distance_walked(int episode) override;

 private:
  std::string read_line();
  FILE* in_;
  FILE* out_;
  bool ask_distance_;
};

// What a brat-walk run gets on its backend: the in-process emulator's truth and stand-ups; with a
// truth file (the device rig's), its truth; beside a real robot, the operator at this terminal when
// stdin is one (nobody to ask otherwise: survival reward only).
class BratWalkBackends {
 public:
  BratWalkBackends(const Connection& conn, bool ask_distance,
                   const std::optional<std::filesystem::path>& truth_file = std::nullopt);
  // A BratWalkTask on robot per call, each with this backend's oracle and operator.
  EnvFactory factory(Robot& robot, const BratWalkConfig& config);

 private:
  std::unique_ptr<WalkOracle> oracle_;
  std::unique_ptr<WalkOperator> operator_;
};

}  // namespace gaitlab::host
