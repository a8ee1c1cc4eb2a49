#pragma once
// One way to reach a robot for every subcommand: a real port, hostd's own emulator over a pty, or
// the emulator in-process. Whatever the backend, the caller gets a Robot speaking the same protocol.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "host/app/emulator_process.hpp"
#include "host/app/inprocess_transport.hpp"
#include "host/link/session.hpp"

namespace gaitlab::host {

enum class Backend { Port, EmulatorPty, EmulatorInProcess };

struct ConnectOptions {
  std::optional<std::string> port;  // set => Backend::Port
  bool in_process = false;          // with no port: the emulator inside hostd instead of over a pty
  uint32_t baud = kDefaultBaud;
  std::string robot = "mega";
  uint64_t seed = 1;                // the emulator's seed
  std::filesystem::path emulator_events;  // where a spawned gaitlab-emu writes its events
  SessionOptions session;
  // brat-node over tcp:// (docs/brat.md, "Who drives the robot"): its shared secret, and whether
  // to take the session over from another host.
  std::optional<std::string> secret_file;
  bool take_over = false;
};

struct Connection {
  Backend backend = Backend::Port;
  std::unique_ptr<EmulatorProcess> emulator;  // declared first: destroyed after the session
  std::unique_ptr<Robot> robot;
  EmulatorAccess* in_process = nullptr;  // in-process only: the emulator behind the robot
};

// A hostd built without the emulator (the Pi build) has only Backend::Port: throws ConfigError naming
// the emulator backend `options` asks for. connect_for_run() checks it first; `train` also checks it
// before it creates a run directory.
void require_backend_built(const ConnectOptions& options);

// The --port and --baud a user gave, checked before anything is created: a malformed tcp:// URL or a
// baud rate of 0 is a ConfigError naming the value (exit 2), not a link failure.
void check_port_argument(const std::string& port, uint32_t baud);

// Connects for a run (train, eval) and clears a latched e-stop: every hostd leaves the robot
// e-stopped, and a brat-node outlives the connection, so without it the run's commands would not
// move anything. Starting a run is the operator's go-ahead; probe leaves the state as it is.
// Throws LinkError (nothing answers, versions disagree), std::runtime_error (emulator missing), or
// Interrupted when Ctrl-C arrives while it waits for the robot.
Connection connect_for_run(const ConnectOptions& options);

const char* backend_name(Backend b);

// --secret-file and --take-over into `session`: both need a --port, the secret a tcp:// one (only
// brat-node's TCP link asks for it). Throws ConfigError naming the flag or the secret file.
void apply_link_flags(const std::optional<std::string>& port, const std::optional<std::string>& secret_file,
                      bool take_over, SessionOptions& session);

}  // namespace gaitlab::host
