#include "sim/faultlink/bench.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/faultlink/relay.hpp"

namespace gaitlab::faultlink {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path bin_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A child whose stdout and stderr go to `log` (a file: nobody has to drain a pipe), killed with
// this process (PR_SET_PDEATHSIG) and by the destructor if still running.
class Child {
 public:
  Child(std::vector<std::string> args, const fs::path& log) {
    if (!fs::exists(args[0])) throw std::runtime_error("cannot start " + args[0] + ": it does not exist (build it)");
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot create " + log.string() + ": " + std::strerror(errno));
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(1);
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fd);
    if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  ~Child() {
    if (pid_ > 0 && !code_) {
      ::kill(pid_, SIGKILL);
      wait(std::chrono::seconds(10));
    }
  }
  void signal(int sig) { ::kill(pid_, sig); }
  // Exit code (128 + signal when killed); -1 when it is still running at the deadline.
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!code_) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (Clock::now() >= deadline) return -1;
      // A bench polls a child it did not write: there is nothing to wait on but its exit.
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return *code_;
  }

 private:
  pid_t pid_ = -1;
  std::optional<int> code_;
};

struct Condition {
  std::string name;
  std::vector<Fault> faults;
  int64_t steps;
};

Fault whole_run(FaultKind kind, double value) {
  Fault f;
  f.kind = kind;
  f.value = value;
  return f;
}

nlohmann::json run_one(const Condition& c, const BenchOptions& o, const fs::path& dir) {
  const fs::path emu_pty = dir / "emu", host_pty = dir / "host";
  Child emu({(bin_dir() / "gaitlab-emu").string(), "--robot", "mega", "--pty", emu_pty.string(), "--seed",
             std::to_string(o.seed)},
            dir / "emu.log");
  const auto ready_deadline = Clock::now() + std::chrono::seconds(20);
  while (read_text(dir / "emu.log").find("\"listening\"") == std::string::npos) {
    if (Clock::now() > ready_deadline) throw std::runtime_error("gaitlab-emu did not start: " + read_text(dir / "emu.log"));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  RelayOptions ro;
  ro.node = emu_pty.string();
  ro.host_pty = host_pty.string();
  ro.seed = o.seed;
  for (const Fault& f : c.faults) ro.schedule.add(f);
  std::vector<nlohmann::json> events;
  Relay relay(ro, [&](const nlohmann::json& e) { events.push_back(e); });
  int stop[2];
  if (::pipe2(stop, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::string relay_error;
  std::thread relay_thread([&] {
    try {
      relay.run(stop[0]);
    } catch (const std::exception& e) {
      relay_error = e.what();
    }
  });

  const auto t0 = Clock::now();
  Child hostd({(bin_dir() / "hostd").string(), "train", "--robot", "mega", "--learner", "dqn", "--port",
               host_pty.string(), "--steps", std::to_string(c.steps), "--seed", std::to_string(o.seed), "--quiet",
               "--run-dir", (dir / "runs").string()},
              dir / "hostd.log");
  const int code = hostd.wait(std::chrono::milliseconds(std::llround(o.max_run_s * 1000.0)));
  const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  [[maybe_unused]] ssize_t w = ::write(stop[1], "x", 1);
  relay_thread.join();
  ::close(stop[0]);
  ::close(stop[1]);
  emu.signal(SIGTERM);
  emu.wait(std::chrono::seconds(10));

  const nlohmann::json counters = relay.counters_event();
  const auto& to_node = counters["to_node"];
  const auto& to_host = counters["to_host"];
  auto both = [&](const char* key) { return to_node[key].get<uint64_t>() + to_host[key].get<uint64_t>(); };
  const uint64_t hellos = to_node["sent_frames"]["hellos"].get<uint64_t>();
  // Sessions the node started: a reconnect starts one, and so does each HELLO of a handshake the
  // node answered but the host gave up on.
  const std::string emu_log = read_text(dir / "emu.log");
  int64_t sessions = 0;
  for (size_t at = emu_log.find("\"event\":\"session\""); at != std::string::npos;
       at = emu_log.find("\"event\":\"session\"", at + 1)) {
    ++sessions;
  }
  nlohmann::json r = {{"link", c.name},
                      {"steps", c.steps},
                      {"exit", code},
                      {"wall_s", wall_s},
                      {"steps_per_s", code == 0 ? nlohmann::json(c.steps / wall_s) : nlohmann::json(nullptr)},
                      {"commands_sent", to_node["sent_frames"]["joint_commands"]},
                      {"retransmits", to_node["sent_frames"]["retransmits"]},
                      {"hellos", hellos},
                      {"node_sessions", sessions},
                      {"bytes_dropped", both("dropped")},
                      {"bytes_flipped", both("flipped")},
                      {"bytes_duplicated", both("duplicated")}};
  if (code == -1) r["exit"] = "none within --max-run-s";
  if (code != 0) {
    const std::string err = read_text(dir / "hostd.log");
    r["hostd_log_tail"] = err.substr(err.size() > 600 ? err.size() - 600 : 0);
  }
  if (!relay_error.empty()) r["relay_error"] = relay_error;
  return r;
}

}  // namespace

int run_bench(const BenchOptions& o) {
  if (o.steps < 1 || o.steps > 1000000) throw std::invalid_argument("--steps " + std::to_string(o.steps) + " is outside 1..1000000");
  if (o.delay_steps < 1 || o.delay_steps > 1000000) {
    throw std::invalid_argument("--delay-steps " + std::to_string(o.delay_steps) + " is outside 1..1000000");
  }
  if (!(o.max_run_s >= 1.0 && o.max_run_s <= 86400.0)) {
    throw std::invalid_argument("--max-run-s " + std::to_string(o.max_run_s) + " is outside 1..86400");
  }
  if (!(o.rate > 0.0 && o.rate <= 1.0)) throw std::invalid_argument("--rate " + std::to_string(o.rate) + " is outside (0, 1]");
  if (!(o.delay_ms > 0.0 && o.delay_ms <= kMaxDelayMs)) {
    throw std::invalid_argument("--delay-ms " + std::to_string(o.delay_ms) + " is outside (0, 60000]");
  }
  const std::string pct = std::to_string(o.rate * 100.0).substr(0, 4);
  const std::string ms = std::to_string(static_cast<int>(std::lround(o.delay_ms)));
  // The delay run is shorter (every step waits a full round trip), so it has its own clean run.
  const std::vector<Condition> conditions = {
      {"clean", {}, o.steps},
      {"drop " + pct + "%", {whole_run(FaultKind::Drop, o.rate)}, o.steps},
      {"flip " + pct + "%", {whole_run(FaultKind::Flip, o.rate)}, o.steps},
      {"dup " + pct + "%", {whole_run(FaultKind::Dup, o.rate)}, o.steps},
      {"clean", {}, o.delay_steps},
      {"delay " + ms + " ms", {whole_run(FaultKind::Delay, o.delay_ms)}, o.delay_steps},
  };
  char tmpl[] = "/tmp/gaitlab-faultlink-bench-XXXXXX";
  if (!::mkdtemp(tmpl)) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  const fs::path root = tmpl;
  nlohmann::json runs = nlohmann::json::array();
  double clean_rate = 0.0;
  bool all_ok = true;
  for (size_t i = 0; i < conditions.size(); ++i) {
    const fs::path dir = root / std::to_string(i);
    fs::create_directories(dir);
    nlohmann::json r = run_one(conditions[i], o, dir);
    if (conditions[i].name == "clean") clean_rate = r["steps_per_s"].is_number() ? r["steps_per_s"].get<double>() : 0.0;
    r["slowdown"] = r["exit"] == 0 && clean_rate > 0 ? nlohmann::json(clean_rate / r["steps_per_s"].get<double>()) : nlohmann::json(nullptr);
    all_ok = all_ok && r["exit"] == 0;
    std::cerr << r.dump() << '\n';  // progress: a full bench takes minutes
    runs.push_back(r);
  }
  std::error_code ec;
  fs::remove_all(root, ec);
  std::cout << nlohmann::json{{"bench", "link-faults"}, {"robot", "mega"}, {"learner", "dqn"}, {"seed", o.seed},
                              {"runs", runs}}
                   .dump()
            << '\n';
  return all_ok ? 0 : 1;
}

}  // namespace gaitlab::faultlink
