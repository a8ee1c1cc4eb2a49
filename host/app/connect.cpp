#include "host/app/connect.hpp"

#include "host/app/emulator_support.hpp"
#include "host/app/inprocess_transport.hpp"

namespace gaitlab::host {

const char* backend_name(Backend b) {
  switch (b) {
    case Backend::Port: return "port";
    case Backend::EmulatorPty: return "emulator-pty";
    case Backend::EmulatorInProcess: return "emulator-in-process";
  }
  return "unknown";
}

void require_backend_built(const ConnectOptions& options) {
  if (options.port) return;
  if (options.in_process) {
    require_emulator("--in-process (and --robot brat without --port, which runs in-process)", kGivePortOrWorkstation);
  }
  require_emulator("--emulate (and --robot mega without --port: gaitlab-emu over a pty)", kGivePortOrWorkstation);
}

Connection connect_robot(const ConnectOptions& options) {
  require_backend_built(options);
  Connection c;
  if (options.port) {
    c.backend = Backend::Port;
    c.robot = Session::open_port(*options.port, options.baud, options.session);
    return c;
  }
  if (options.in_process) {
    c.backend = Backend::EmulatorInProcess;
    c.robot = Session::open(make_inprocess_transport(options.robot, options.seed, &c.in_process), options.session);
    return c;
  }
  c.backend = Backend::EmulatorPty;
  EmulatorProcessOptions emu;
  emu.robot = options.robot;
  emu.seed = options.seed;
  emu.events_log = options.emulator_events;
  c.emulator = std::make_unique<EmulatorProcess>(emu);
  c.robot = Session::open_port(c.emulator->port().string(), options.baud, options.session);
  return c;
}

Connection connect_for_run(const ConnectOptions& options) {
  Connection c = connect_robot(options);
  c.robot->resume();
  return c;
}

}  // namespace gaitlab::host
