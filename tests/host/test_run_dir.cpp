#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "host/run/run_context.hpp"
#include "host/run/run_dir.hpp"

using namespace gaitlab::host;
namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("gaitlab-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
}  // namespace

TEST_CASE("atomic_write replaces the file whole and leaves no temporary behind") {
  const fs::path dir = fresh_dir("atomic");
  const fs::path f = dir / "state.json";
  atomic_write(f, "old");
  atomic_write(f, "new contents");
  std::ifstream in(f);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  CHECK(text == "new contents");
  CHECK_FALSE(fs::exists(dir / "state.json.tmp"));
  fs::remove_all(dir);
}

TEST_CASE("a run directory is never overwritten (a taken id gets a suffix) and resumes from its checkpoint") {
  const fs::path root = fresh_dir("runs");
  {
    RunDir run = RunDir::create(root, "r1");
    run.write_config({{"seed", 3}});
    run.write_checkpoint({{"episode", 7}});
    run.append_log({{"episode", 0}, {"reward_window", 0.1}});
  }
  CHECK(RunDir::create(root, "r1").path().filename() == "r1-2");
  RunDir again = RunDir::open(root / "r1");
  CHECK(again.read_config()["seed"] == 3);
  REQUIRE(again.read_checkpoint());
  CHECK((*again.read_checkpoint())["episode"] == 7);
  CHECK_THROWS_WITH(RunDir::open(root / "nothing"), Catch::Contains("not a run directory"));
  fs::create_directories(root / "empty");
  CHECK_THROWS_WITH(RunDir::open(root / "empty"), Catch::Contains("not a run directory"));
  fs::remove_all(root);
}

TEST_CASE("a torn last log line is skipped, the lines before it kept") {
  const fs::path root = fresh_dir("torn");
  RunDir run = RunDir::create(root, "r");
  run.append_log({{"episode", 0}});
  run.append_log({{"episode", 1}});
  {
    std::ofstream out(run.log_path(), std::ios::app);
    out << "{\"episode\": 2, \"rew";
  }
  const auto lines = run.read_log();
  REQUIRE(lines.size() == 2);
  CHECK(lines[1]["episode"] == 1);
  fs::remove_all(root);
}

TEST_CASE("the learning curve is plotted to a png by gnuplot") {
  const fs::path root = fresh_dir("curve");
  RunDir run = RunDir::create(root, "r");
  for (int i = 0; i < 20; ++i) run.append_log({{"episode", i}, {"reward_window", 0.01 * i}, {"episode_return", i}});
  std::string error;
  REQUIRE(plot_curve(run.log_path(), run.curve_path(), "test", &error));
  std::ifstream png(run.curve_path(), std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  CHECK(std::string(magic + 1, 3) == "PNG");
  fs::remove_all(root);
}

TEST_CASE("a run with no finished episode gets no curve, and the reason says so") {
  const fs::path root = fresh_dir("curve");
  RunDir run = RunDir::create(root, "r");
  std::string error;
  CHECK_FALSE(plot_curve(run.log_path(), run.curve_path(), "empty", &error));
  CHECK_THAT(error, Catch::Contains("no episode finished"));
  CHECK_FALSE(fs::exists(run.curve_path()));
  fs::remove_all(root);
}

TEST_CASE("a run whose path holds a quote, a dollar and spaces still gets its curve") {
  const fs::path root = fresh_dir("curve") / "it's $HOME; `x`";
  fs::create_directories(root);
  RunDir run = RunDir::create(root, "r");
  for (int i = 0; i < 5; ++i) run.append_log({{"episode", i}, {"reward_window", 0.1 * i}, {"episode_return", i}});
  std::string error;
  const bool plotted = plot_curve(run.log_path(), run.curve_path(), "Bob's run", &error);
  INFO(error);
  CHECK(plotted);
  CHECK(fs::file_size(run.curve_path()) > 0);
  CHECK(gnuplot_quoted("it's") == "'it''s'");
  fs::remove_all(root.parent_path());
}

TEST_CASE("the run context stops at the first budget that is spent and logs every episode") {
  const fs::path root = fresh_dir("ctx");
  RunDir run = RunDir::create(root, "r");
  RunContext ctx(run, Budget{100, 5, 0}, nullptr);
  CHECK_FALSE(ctx.should_stop(99, 4));
  CHECK(ctx.should_stop(100, 0));
  CHECK(std::string(ctx.stop_reason()) == "steps");
  CHECK(ctx.should_stop(0, 5));
  CHECK(std::string(ctx.stop_reason()) == "episodes");
  RunContext generational(run, Budget{0, 0, 3, 0}, nullptr);
  CHECK_FALSE(generational.should_stop(1000, 10, 2));
  CHECK(generational.should_stop(1000, 10, 3));
  CHECK(std::string(generational.stop_reason()) == "generations");
  EpisodeStats s;
  s.episode = 0;
  s.reward_window = 0.25;
  s.extra = {{"losses/td_loss", 0.5}};
  ctx.on_episode(s);
  const auto lines = run.read_log();
  REQUIRE(lines.size() == 1);
  CHECK(lines[0]["reward_window"] == 0.25);
  CHECK(lines[0]["losses/td_loss"] == 0.5);
  CHECK(lines[0].contains("wall_s"));
  fs::remove_all(root);
}
