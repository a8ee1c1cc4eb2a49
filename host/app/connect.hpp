#pragma once
// One way to reach a robot for every subcommand: a real port, hostd's own emulator over a pty, or
// the emulator in-process. Whatever the backend, the caller gets a Robot speaking the same protocol.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "host/app/backend.hpp"
#include "host/app/emulator_process.hpp"
#include "host/app/inprocess_transport.hpp"
#include "host/link/session.hpp"

namespace gaitlab::host {

struct ConnectOptions {
  std::optional<std::string> port;  // --port (resolve_backend: then Backend::Port)
  bool in_process = false;          // --in-process (resolve_backend: the emulator inside hostd)
  uint32_t baud = kDefaultBaud;
  std::string robot = "mega";
  uint64_t seed = 1;                // the emulator's seed
  bool pushes = false;              // --pushes: the emulated Mega's world pushes it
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

// The --port and --baud a user gave, checked before anything is created: a malformed tcp:// URL or a
// baud rate of 0 is a ConfigError naming the value (exit 2), not a link failure.
void check_port_argument(const std::string& port, uint32_t baud);

// Connects for a run (train, eval) and clears a latched e-stop: every hostd leaves the robot
// e-stopped, and a brat-node outlives the connection, so without it the run's commands would not
// move anything. Starting a run is the operator's go-ahead; probe leaves the state as it is.
// Throws LinkError (nothing answers, versions disagree), std::runtime_error (emulator missing), or
// Interrupted when Ctrl-C arrives while it waits for the robot.
// `backend` is resolve_backend()'s answer for these options (not Backend::Simulated, which has no
// robot to connect to).
Connection connect_for_run(Backend backend, const ConnectOptions& options);

// --secret-file and --take-over into `session`: both need a --port, the secret a tcp:// one (only
// brat-node's TCP link asks for it). Throws ConfigError naming the flag or the secret file.
void apply_link_flags(const std::optional<std::string>& port, const std::optional<std::string>& secret_file,
                      bool take_over, SessionOptions& session);

}  // namespace gaitlab::host
