#pragma once
// Where a run's robot is — decided once, here, for train, eval and compare (docs/backends.md lists
// what each backend runs). Every flag that picks or constrains the backend is checked in the same
// place, before anything is created, so a run directory never holds a run that cannot start.
#include <optional>
#include <string>

namespace gaitlab::host {

enum class Backend {
  Simulated,          // a simulated task (walker): the physics is the Env, there is no robot or protocol
  Port,               // a real link: serial device, pty, or brat-node's tcp://
  EmulatorPty,        // gaitlab-emu spawned by hostd, over a pty
  EmulatorInProcess,  // the emulator inside hostd, behind the same protocol
};

// As config.json's run.backend says it: "simulated", "port", "emulator-pty", "emulator-in-process".
const char* backend_name(Backend b);

struct BackendRequest {
  std::string command;  // "train", "eval", "compare": named in the message of a missing emulator
  std::string task;
  std::string robot;
  std::optional<std::string> port;  // --port
  bool in_process = false;          // --in-process
  bool emulate = false;             // --emulate
  bool pushes = false;              // --pushes
};

// The backend the request gets. Throws ConfigError (exit 2) naming the flags that do not go together
// (--port with --emulate, --in-process or a simulated task), or the backend this hostd was built
// without (the Pi build has only Port).
Backend resolve_backend(const BackendRequest& request);

}  // namespace gaitlab::host
