#include "host/run/run_context.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>

#include "host/run/log_keys.hpp"

namespace gaitlab::host {

std::atomic<bool>& stop_requested() {
  static std::atomic<bool> flag{false};
  return flag;
}

namespace {
int g_stop_pipe[2] = {-1, -1};

extern "C" void on_stop_signal(int) {
  stop_requested().store(true);
  const int saved = errno;  // write() may change it under the interrupted code
  if (g_stop_pipe[1] >= 0) {
    const ssize_t n = ::write(g_stop_pipe[1], "!", 1);
    (void)n;  // a full pipe is already readable
  }
  errno = saved;
}

nlohmann::json log_stamp(int64_t log_lines) { return {{"log_lines", log_lines}}; }
}  // namespace

int stop_wake_fd() { return g_stop_pipe[0]; }

void install_stop_handlers() {
  // Non-blocking both ends: a handler never blocks on a full pipe, a reader never on an empty one.
  if (g_stop_pipe[0] < 0 && ::pipe2(g_stop_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
  }
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double budget_spent(const Budget& b, int64_t total_steps, int64_t episodes, int64_t generations, double wall_s) {
  double spent = 0.0;
  auto share = [&spent](double done, double limit) {
    if (limit > 0) spent = std::max(spent, done / limit);
  };
  share(static_cast<double>(total_steps), static_cast<double>(b.steps));
  share(static_cast<double>(episodes), static_cast<double>(b.episodes));
  share(static_cast<double>(generations), static_cast<double>(b.generations));
  share(wall_s, b.minutes * 60.0);
  return std::clamp(spent, 0.0, 1.0);
}

std::string progress_bar(const Budget& budget, const EpisodeStats& s, double wall_s) {
  const double frac = budget_spent(budget, s.total_steps, s.total_episodes, s.generations, wall_s);
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(frac * kWidth);
  const bool population = s.generations > 0;
  char line[256];
  std::snprintf(line, sizeof line, "\r[%.*s%*s] %3.0f%%  %s %lld  steps %lld  return %8.2f  window %+.4f ", filled,
                "##############################", kWidth - filled, "", frac * 100.0,
                population ? "generation" : "episode",
                static_cast<long long>(population ? s.generations : s.episode), static_cast<long long>(s.total_steps),
                s.episode_return, s.reward_window);
  return line;
}

RunContext::RunContext(RunDir& run, const Budget& budget, FILE* progress_out, SecondsClock clock)
    : run_(run),
      budget_(budget),
      out_(progress_out),
      tty_(progress_out && ::isatty(::fileno(progress_out))),
      clock_(std::move(clock)),
      start_s_(clock_()) {}

double RunContext::wall_s() const { return clock_() - start_s_; }

bool RunContext::should_stop(int64_t total_steps, int64_t episodes) const {
  if (stop_requested().load()) {
    stop_reason_ = "interrupted";
  } else if (budget_.steps > 0 && total_steps >= budget_.steps) {
    stop_reason_ = "steps";
  } else if (budget_.episodes > 0 && episodes >= budget_.episodes) {
    stop_reason_ = "episodes";
  } else if (budget_.minutes > 0 && wall_s() >= budget_.minutes * 60.0) {
    stop_reason_ = "minutes";
  } else {
    return false;
  }
  return true;
}

bool RunContext::should_stop(int64_t total_steps, int64_t episodes, int64_t generations) const {
  if (should_stop(total_steps, episodes)) return true;
  if (budget_.generations > 0 && generations >= budget_.generations) {
    stop_reason_ = "generations";
    return true;
  }
  return false;
}

void RunContext::on_episode(const EpisodeStats& s) {
  const double wall = wall_s();
  if (episodes_logged_ == 0) steps_before_ = s.total_steps - s.steps;
  const double own_steps = static_cast<double>(s.total_steps - steps_before_);
  nlohmann::json line = {{"episode", s.episode},
                         {log_key::kEpisodicReturn, s.episode_return},
                         {log_key::kEpisodicLength,
                          static_cast<double>(s.steps) / static_cast<double>(std::max<int64_t>(1, s.rollouts))},
                         {"total_steps", s.total_steps},
                         {"reward_window", s.reward_window},
                         {"falls", s.falls},
                         {"rollouts", s.rollouts},
                         {"wall_s", wall},
                         {log_key::kSps, wall > 0.0 ? own_steps / wall : 0.0}};
  if (s.extra.is_object()) line.update(s.extra);
  run_.append_log(line);
  if (episodes_logged_ == 0) first_ = s;
  last_ = s;
  ++episodes_logged_;
  if (!out_) return;
  if (tty_) {
    std::fputs(progress_bar(budget_, s, wall).c_str(), out_);
  } else {
    std::fprintf(out_, "episode %lld steps %lld return %.3f reward_window %.4f falls %lld wall_s %.1f\n",
                 static_cast<long long>(s.episode), static_cast<long long>(s.total_steps), s.episode_return,
                 s.reward_window, static_cast<long long>(s.falls), wall);
  }
  std::fflush(out_);
}

void RunContext::save_checkpoint(const nlohmann::json& state) {
  run_.write_checkpoint(state, log_stamp(run_.log_lines()));
}

void RunContext::save(const nlohmann::json& state, const nlohmann::json& policy) {
  run_.write_checkpoint_and_policy(state, policy, log_stamp(run_.log_lines()));
}

void RunContext::save_policy(const nlohmann::json& policy) { run_.write_policy(policy); }

}  // namespace gaitlab::host
