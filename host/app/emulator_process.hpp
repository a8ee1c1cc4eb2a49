#pragma once
// hostd's own gaitlab-emu: started on a fresh pty when no --port is given, so training "against the
// emulator" goes through exactly the serial path a real board uses.
#include <filesystem>
#include <string>
#include <sys/types.h>

namespace gaitlab::host {

struct EmulatorProcessOptions {
  std::string robot = "mega";
  uint64_t seed = 1;
  bool realtime = false;
  bool pushes = false;  // --pushes: the Mega's world pushes it
  std::filesystem::path events_log;  // gaitlab-emu's JSON events go here; empty = a temp file
};

class EmulatorProcess {
 public:
  // Starts build/bin/gaitlab-emu (found next to hostd) and waits up to 10 s for its "listening"
  // event. Throws std::runtime_error naming the binary and what it printed.
  explicit EmulatorProcess(const EmulatorProcessOptions& options);
  ~EmulatorProcess();
  EmulatorProcess(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(const EmulatorProcess&) = delete;

  // The symlink to the pty's slave end: what --port would be.
  const std::filesystem::path& port() const { return port_; }
  const std::filesystem::path& events_log() const { return events_log_; }

 private:
  void wait_listening(const std::filesystem::path& emu, off_t events_start);
  // Ends the child (if running) and removes the temporary folder.
  void stop() noexcept;

  pid_t pid_ = -1;
  std::filesystem::path dir_;
  std::filesystem::path port_;
  std::filesystem::path events_log_;
};

// Removes the folders under `tmp` that an EmulatorProcess of a dead hostd left behind (kill -9 runs
// no destructor): "gaitlab-emu-<pid>-*" of this user whose pid is gone, and older "gaitlab-emu-*"
// holding nothing but a dangling pty link. Every EmulatorProcess calls it on /tmp before making its own.
void remove_stale_emulator_dirs(const std::filesystem::path& tmp);

// Directory of the running executable (/proc/self/exe), where the sibling programs live.
std::filesystem::path bin_dir();

}  // namespace gaitlab::host
