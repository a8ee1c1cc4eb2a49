#include "host/app/backend.hpp"

#include "host/app/emulator_support.hpp"
#include "host/app/tasks.hpp"
#include "host/config/config_error.hpp"

namespace gaitlab::host {

const char* backend_name(Backend b) {
  switch (b) {
    case Backend::Simulated: return "simulated";
    case Backend::Port: return "port";
    case Backend::EmulatorPty: return "emulator-pty";
    case Backend::EmulatorInProcess: return "emulator-in-process";
  }
  return "unknown";
}

Backend resolve_backend(const BackendRequest& r) {
  if (r.port && r.emulate) {
    throw ConfigError("--port " + excerpt(*r.port) + " and --emulate: choose one robot (a port, or the emulator)");
  }
  if (r.port && r.in_process) {
    throw ConfigError("--in-process runs the emulator inside hostd; it cannot go with --port " + excerpt(*r.port));
  }
  if (r.pushes && (r.port || r.robot != "mega")) {
    throw ConfigError(std::string("--pushes makes the emulated Mega's world push it; it cannot go with ") +
                      (r.port ? "--port " + excerpt(*r.port) + " (a real robot's pushes are real)" : "--robot " + r.robot));
  }
  if (is_simulated_task(r.task)) {
    if (r.port) {
      throw ConfigError("--task " + r.task + " is simulated only (in-process); it cannot go with --port " +
                        excerpt(*r.port));
    }
    require_emulator(r.command + ": task \"" + r.task + "\"");
    return Backend::Simulated;
  }
  if (r.port) return Backend::Port;
  // Only the emulator inside hostd can stand a fallen BRAT back up between brat-walk's episodes.
  if (r.in_process || r.robot == "brat") {
    require_emulator(r.command + ": --in-process (and --robot brat without --port, which runs in-process)",
                     kGivePortOrWorkstation);
    return Backend::EmulatorInProcess;
  }
  require_emulator(r.command + ": --emulate (and --robot mega without --port: gaitlab-emu over a pty)",
                   kGivePortOrWorkstation);
  return Backend::EmulatorPty;
}

}  // namespace gaitlab::host
