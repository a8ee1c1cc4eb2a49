#include "host/app/connect.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <exception>
#include <functional>
#include <stdexcept>
#include <mutex>
#include <thread>

#include "firmware/pi/secret_file.hpp"
#include "host/app/emulator_support.hpp"
#include "host/app/inprocess_transport.hpp"
#include "host/config/config_error.hpp"
#include "host/run/run_context.hpp"

namespace gaitlab::host {

void check_port_argument(const std::string& port, uint32_t baud) {
  if (baud == 0) throw ConfigError("--baud 0: a baud rate is > 0 (the boards use 250000)");
  const std::string kTcp = "tcp://";
  if (port.empty()) throw ConfigError("--port \"\": give a serial device, a pty or tcp://host:port");
  if (port.rfind(kTcp, 0) != 0) return;
  const std::string rest = port.substr(kTcp.size());
  const size_t colon = rest.rfind(':');
  const std::string host = colon == std::string::npos ? rest : rest.substr(0, colon);
  const std::string number = colon == std::string::npos ? "" : rest.substr(colon + 1);
  const std::string bad = "--port " + excerpt(port) + ": ";
  if (host.empty() || host == "[]") throw ConfigError(bad + "no host (expected tcp://host:port)");
  if (number.empty()) throw ConfigError(bad + "no port number (expected tcp://host:port)");
  if (number.size() > 5 || number.find_first_not_of("0123456789") != std::string::npos ||
      std::stoul(number) == 0 || std::stoul(number) > 65535) {
    throw ConfigError(bad + "\"" + excerpt(number) + "\" is not a TCP port number (1..65535)");
  }
}

void apply_link_flags(const std::optional<std::string>& port, const std::optional<std::string>& secret_file,
                      bool take_over, SessionOptions& session) {
  if (take_over && !port) throw ConfigError("--take-over needs --port (a brat-node's tcp://HOST:PORT)");
  session.take_over = take_over;
  if (!secret_file) return;
  if (!port || port->rfind("tcp://", 0) != 0) {
    throw ConfigError("--secret-file " + excerpt(*secret_file) + " applies to --port tcp://HOST:PORT (brat-node) only, not to " +
                      (port ? "--port " + excerpt(*port) : std::string("the emulator")));
  }
  try {
    session.secret = pi::read_secret_file(*secret_file);
  } catch (const pi::SecretFileError& e) {
    throw ConfigError(std::string("--secret-file: ") + e.what());
  }
}

namespace {

// Opens the session on a thread of its own while this one waits for it or for Ctrl-C: a handshake
// with a silent board takes seconds of timeouts, and the operator who gives up should not wait them
// out. On Ctrl-C the thread is left behind (it owns nothing of the caller's) and Interrupted thrown;
// hostd then exits without waiting for it.
std::unique_ptr<Robot> open_unless_stopped(std::function<std::unique_ptr<Robot>()> open, const std::string& what) {
  if (stop_wake_fd() < 0) return open();  // no handler: Ctrl-C ends the process anyway
  struct Shared {
    int done[2] = {-1, -1};
    std::unique_ptr<Robot> robot;
    std::exception_ptr error;
    ~Shared() {
      for (int fd : done) {
        if (fd >= 0) ::close(fd);
      }
    }
  };
  auto shared = std::make_shared<Shared>();
  if (::pipe2(shared->done, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
  std::thread worker([shared, open = std::move(open)] {
    try {
      shared->robot = open();
    } catch (...) {
      shared->error = std::current_exception();
    }
    const ssize_t n = ::write(shared->done[1], "!", 1);
    (void)n;
  });
  for (;;) {
    if (stop_requested().load()) {
      worker.detach();
      throw Interrupted("interrupted while connecting to " + what);
    }
    pollfd fds[2] = {{shared->done[0], POLLIN, 0}, {stop_wake_fd(), POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0 && errno != EINTR) {
      worker.detach();
      throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    }
    if (fds[0].revents & POLLIN) break;
  }
  worker.join();
  if (shared->error) std::rethrow_exception(shared->error);
  return std::move(shared->robot);
}

}  // namespace

Connection connect_for_run(Backend backend, const ConnectOptions& options) {
  if (backend == Backend::Simulated || (backend == Backend::Port) != options.port.has_value()) {
    throw std::logic_error(std::string("connect_for_run: backend ") + backend_name(backend) +
                           (options.port ? " with --port " + *options.port : std::string(" without --port")));
  }
  Connection c;
  c.backend = backend;
  // The emulator process starts on this thread: its PR_SET_PDEATHSIG fires when the thread that
  // forked it ends, so a worker thread would take it down with itself.
  std::string what;
  if (backend == Backend::Port) {
    check_port_argument(*options.port, options.baud);
    what = *options.port;
  } else if (backend == Backend::EmulatorInProcess) {
    what = "the emulator (in-process)";
  } else {
    EmulatorProcessOptions emu;
    emu.robot = options.robot;
    emu.seed = options.seed;
    emu.pushes = options.pushes;
    emu.events_log = options.emulator_events;
    c.emulator = std::make_unique<EmulatorProcess>(emu);
    what = "gaitlab-emu on " + c.emulator->port().string();
  }
  const std::string port = c.emulator ? c.emulator->port().string() : options.port.value_or("");
  SessionOptions session = options.session;
  apply_link_flags(options.port, options.secret_file, options.take_over, session);
  auto access = std::make_shared<EmulatorAccess*>(nullptr);
  c.robot = open_unless_stopped(
      [in_process = backend == Backend::EmulatorInProcess, options, session, port, access]() -> std::unique_ptr<Robot> {
        std::unique_ptr<Session> s =
            in_process ? Session::open(make_inprocess_transport(options.robot, options.seed, access.get(), options.pushes), session)
                       : Session::open_port(port, options.baud, session);
        s->resume();
        return s;
      },
      what);
  c.in_process = *access;
  return c;
}

}  // namespace gaitlab::host
