// RunContext's log lines (CleanRL's names, steps per second) and its progress bar, on a fake clock.
#include <catch2/catch.hpp>

#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "host/run/log_keys.hpp"
#include "host/run/run_context.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::host;
namespace fs = std::filesystem;

namespace {

EpisodeStats stats_at(int64_t total_steps, int64_t total_episodes, int64_t generations) {
  EpisodeStats s;
  s.total_steps = total_steps;
  s.total_episodes = total_episodes;
  s.generations = generations;
  s.episode = total_episodes - 1;
  return s;
}

// The percentage a bar shows, e.g. " 50%".
std::string percent(const std::string& bar) {
  const size_t at = bar.find('%');
  return at == std::string::npos || at < 3 ? bar : bar.substr(at - 3, 4);
}

// A pseudo-terminal whose slave end is a FILE* the RunContext sees as a terminal.
class Pty {
 public:
  Pty() {
    REQUIRE(::openpty(&master_, &slave_, nullptr, nullptr, nullptr) == 0);
    file_ = ::fdopen(slave_, "w");
    REQUIRE(file_ != nullptr);
  }
  ~Pty() {
    std::fclose(file_);
    ::close(master_);
  }
  FILE* file() const { return file_; }
  // Reads from the master until `text` has arrived (the pty hands it over asynchronously).
  std::string read_until(const std::string& text) {
    std::string got;
    char buf[512];
    while (got.find(text) == std::string::npos) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 10'000) <= 0) break;  // a generous bound on a loaded machine, not a wait for time
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) break;
      got.append(buf, static_cast<size_t>(n));
    }
    return got;
  }

 private:
  int master_ = -1;
  int slave_ = -1;
  FILE* file_ = nullptr;
};

}  // namespace

TEST_CASE("the progress bar follows whichever budget is set: steps, episodes, generations or minutes") {
  CHECK(percent(progress_bar(Budget{1000, 0, 0, 0}, stats_at(250, 3, 0), 1.0)) == " 25%");
  CHECK(percent(progress_bar(Budget{0, 20, 0, 0}, stats_at(5000, 10, 0), 1.0)) == " 50%");
  // A population learner's generations: 3 of 4, whatever its episodes and steps.
  CHECK(percent(progress_bar(Budget{0, 0, 4, 0}, stats_at(90000, 450, 3), 1.0)) == " 75%");
  CHECK(percent(progress_bar(Budget{0, 0, 0, 2.0}, stats_at(10, 1, 0), 30.0)) == " 25%");
  // With two budgets the one nearer its end, as that one stops the run.
  CHECK(percent(progress_bar(Budget{1000, 0, 0, 1.0}, stats_at(100, 1, 0), 45.0)) == " 75%");
  CHECK(percent(progress_bar(Budget{}, stats_at(100, 1, 0), 45.0)) == "  0%");
  CHECK(budget_spent(Budget{10, 0, 0, 0}, 25, 0, 0, 0.0) == 1.0);
  CHECK(progress_bar(Budget{0, 0, 4, 0}, stats_at(90000, 450, 3), 1.0).find("generation 3") != std::string::npos);
  CHECK(progress_bar(Budget{0, 20, 0, 0}, stats_at(5000, 10, 0), 1.0).find("episode 9") != std::string::npos);
}

TEST_CASE("a minutes budget stops the run at its minute on the run's clock and fills the bar towards it") {
  const fs::path root = gaitlab::test::fresh_dir("gaitlab-test", "run-context-minutes");
  RunDir run = RunDir::create(root, "minutes");
  double now_s = 1000.0;  // the fake clock; the run starts at 1000 s
  Pty pty;
  RunContext ctx(run, Budget{0, 0, 0, 2.0}, pty.file(), [&now_s] { return now_s; });

  now_s = 1000.0 + 119.999;
  CHECK_FALSE(ctx.should_stop(10, 1));
  now_s = 1000.0 + 60.0;
  EpisodeStats s = stats_at(300, 1, 0);
  s.steps = 300;
  ctx.on_episode(s);
  const std::string bar = pty.read_until("window");
  CHECK(percent(bar) == " 50%");
  CHECK(bar.find("[###############               ]") != std::string::npos);
  const auto lines = run.read_log();
  REQUIRE(lines.size() == 1);
  CHECK(lines[0]["wall_s"] == 60.0);
  CHECK(lines[0][log_key::kSps] == 5.0);

  now_s = 1000.0 + 120.0;
  CHECK(ctx.should_stop(10, 1));
  CHECK(std::string(ctx.stop_reason()) == "minutes");
  fs::remove_all(root);
}

TEST_CASE("a log line has CleanRL's names, and its SPS counts only the steps this process took") {
  const fs::path root = gaitlab::test::fresh_dir("gaitlab-test", "run-context-sps");
  RunDir run = RunDir::create(root, "sps");
  double now_s = 0.0;
  RunContext ctx(run, Budget{}, nullptr, [&now_s] { return now_s; });
  // A resume: 1000 steps came before this process; its first generation takes 400 over 4 rollouts.
  EpisodeStats s = stats_at(1400, 4, 1);
  s.steps = 400;
  s.rollouts = 4;
  s.episode_return = 12.5;
  now_s = 10.0;
  ctx.on_episode(s);
  s = stats_at(1800, 8, 2);
  s.steps = 400;
  s.rollouts = 4;
  now_s = 20.0;
  ctx.on_episode(s);
  const auto lines = run.read_log();
  REQUIRE(lines.size() == 2);
  CHECK(lines[0][log_key::kEpisodicReturn] == 12.5);
  CHECK(lines[0][log_key::kEpisodicLength] == 100.0);
  CHECK(lines[0][log_key::kSps] == 40.0);
  CHECK(lines[1][log_key::kSps] == 40.0);
  CHECK_FALSE(lines[0].contains("episode_return"));
  CHECK_FALSE(lines[0].contains("steps"));
  fs::remove_all(root);
}

TEST_CASE("a line's return is read under CleanRL's name and under the name older logs used") {
  CHECK(logged_return({{"charts/episodic_return", 3.5}}, 0.0) == 3.5);
  CHECK(logged_return({{"episode_return", -2.0}}, 0.0) == -2.0);
  CHECK(logged_return({{"episode", 1}}, 7.0) == 7.0);
}
