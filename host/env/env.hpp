#pragma once
// Env = robot + task, Gym-style. A learner sees only this; it never knows whether the robot is a
// board on a serial port, the emulator over a pty, or the emulator in-process.
#include <cstdint>
#include <string>
#include <vector>

namespace gaitlab::host {

struct EnvSpec {
  std::string name;        // task name, e.g. "mega-balance"
  int obs_dim = 0;         // length of every observation
  int action_count = 0;    // discrete actions 0..action_count-1
};

struct StepResult {
  std::vector<float> obs;
  double reward = 0.0;
  bool terminated = false;  // the task ended the episode (e.g. a fall)
  bool truncated = false;   // the episode hit its step limit
  bool fell = false;        // tilt beyond the task's threshold on this step
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const EnvSpec& spec() const = 0;
  virtual std::vector<float> reset() = 0;
  virtual StepResult step(int action) = 0;
};

}  // namespace gaitlab::host
