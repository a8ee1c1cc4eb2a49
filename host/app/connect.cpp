#include "host/app/connect.hpp"

#include "firmware/pi/secret_file.hpp"
#include "host/app/emulator_support.hpp"
#include "host/app/inprocess_transport.hpp"
#include "host/config/config_error.hpp"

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

void apply_link_flags(const std::optional<std::string>& port, const std::optional<std::string>& secret_file,
                      bool take_over, SessionOptions& session) {
  if (take_over && !port) throw ConfigError("--take-over needs --port (a brat-node's tcp://HOST:PORT)");
  session.take_over = take_over;
  if (!secret_file) return;
  if (!port || port->rfind("tcp://", 0) != 0) {
    throw ConfigError("--secret-file " + *secret_file + " applies to --port tcp://HOST:PORT (brat-node) only, not to " +
                      (port ? "--port " + *port : std::string("the emulator")));
  }
  try {
    session.secret = pi::read_secret_file(*secret_file);
  } catch (const pi::SecretFileError& e) {
    throw ConfigError(std::string("--secret-file: ") + e.what());
  }
}

Connection connect_robot(const ConnectOptions& options) {
  require_backend_built(options);
  Connection c;
  if (options.port) {
    c.backend = Backend::Port;
    SessionOptions session = options.session;
    apply_link_flags(options.port, options.secret_file, options.take_over, session);
    c.robot = Session::open_port(*options.port, options.baud, session);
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
