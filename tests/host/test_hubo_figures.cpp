#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "host/app/hubo_figures.hpp"

using namespace gaitlab::host;
namespace fs = std::filesystem;

namespace {

// Removed even when a REQUIRE fails half-way, so a failing run leaves nothing in /tmp.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("gaitlab-test-hubo-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

void write(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  REQUIRE(out.good());
}

std::string trials_csv(bool with_velocity) {
  std::ostringstream out;
  out << "trial,success,steps,sway_m,final_velocity_mps,max_roll_deg,max_pitch_deg,epsilon_coronal,"
         "epsilon_sagittal,explored\n";
  for (int k = 1; k <= 8; ++k) {
    // Parameters settling as a learner's would, so the figure shows two distinct curves.
    out << k << ',' << (k % 3 == 0 ? 1 : 0) << ',' << k % 4 + 1 << ',' << 0.05 - 0.03 / k << ','
        << (with_velocity ? 0.3 + 0.1 * std::sin(k) : 0.0) << ",3.5,2.1,0.1,0.1," << k % 2 << '\n';
  }
  return out.str();
}

// A trajectory as docs/hubo-runs.md lays it out (comments, header, rows, nan in the ZMP while no
// foot is down), cut to the columns the figures read plus a few they do not; `drop` leaves one out.
std::string trajectory_csv(const std::string& drop = "") {
  const std::vector<std::string> columns = {
      "t",           "step",         "torso_x",      "torso_y",      "torso_z",      "zmp_x",    "zmp_y",
      "com_x",       "com_y",        "com_z",        "roll_deg",     "pitch_deg",    "l_sole_x", "l_sole_y",
      "l_sole_z",    "r_sole_x",     "r_sole_y",     "r_sole_z",     "l_contact",    "r_contact", "ref_torso_x",
      "ref_torso_y", "ref_torso_z",  "ref_l_sole_x", "ref_l_sole_y", "ref_l_sole_z", "ref_r_sole_x",
      "ref_r_sole_y", "ref_r_sole_z"};
  std::ostringstream out;
  out << "# gaitlab humanoid trajectory v1\n# robot hubo\n# task hubo-forward\n# step_length_m 0.15\n"
         "# dt_s 0.001\n# every_ticks 10\n# bodies torso\n";
  std::string sep;
  for (const std::string& c : columns) {
    if (c == drop) continue;
    out << sep << c;
    sep = ",";
  }
  out << '\n';
  for (int i = 0; i < 60; ++i) {
    const double t = 0.01 * i, w = 2.0 * M_PI * t;
    const double l_z = std::max(0.0, 0.04 * std::sin(w)), r_z = std::max(0.0, -0.04 * std::sin(w));
    const bool airborne = i % 20 == 5;  // a tick with no foot down: the ZMP does not exist
    const std::vector<std::string> values = {
        std::to_string(t), std::to_string(i / 20), std::to_string(0.1 * t), std::to_string(0.05 * std::sin(w)),
        "0.8", airborne ? "nan" : "0.01", airborne ? "nan" : "-0.02", std::to_string(0.1 * t + 0.01),
        std::to_string(0.045 * std::sin(w)), "0.75", std::to_string(2.0 * std::sin(w)),
        std::to_string(1.0 + std::cos(w)), std::to_string(0.1 * t), "0.09", std::to_string(l_z),
        std::to_string(0.1 * t + 0.02), "-0.09", std::to_string(r_z), l_z == 0.0 ? "1" : "0", r_z == 0.0 ? "1" : "0",
        std::to_string(0.1 * t), std::to_string(0.05 * std::sin(w)), "0.8", std::to_string(0.1 * t), "0.09",
        std::to_string(1.1 * l_z), std::to_string(0.1 * t + 0.02), "-0.09", std::to_string(1.1 * r_z)};
    sep.clear();
    for (size_t c = 0; c < columns.size(); ++c) {
      if (columns[c] == drop) continue;
      out << sep << values[c];
      sep = ",";
    }
    out << '\n';
  }
  return out.str();
}

bool is_png(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[8] = {};
  in.read(head, 8);
  return in.gcount() == 8 && std::string(head, 8) == std::string("\x89PNG\r\n\x1a\n", 8);
}

const std::vector<std::string> kFigures = {"parameter.png", "posture.png", "com.png", "feet.png"};

}  // namespace

TEST_CASE("plot_hubo_figures draws the four figures into a directory it creates", "[hubo]") {
  const bool with_velocity = GENERATE(true, false);  // hubo-forward, then hubo-step (no y2 series)
  TempDir dir(with_velocity ? "forward" : "step");
  write(dir.path / "trials.csv", trials_csv(with_velocity));
  fs::create_directories(dir.path / "trajectories");
  write(dir.path / "trajectories" / "eval-1.csv", trajectory_csv());
  const fs::path figures = dir.path / "figures";
  std::string error;
  REQUIRE(plot_hubo_figures(dir.path / "trials.csv", dir.path / "trajectories" / "eval-1.csv", figures,
                            with_velocity ? "hubo-forward seed 000" : "hubo-step seed 000", &error));
  CHECK(error.empty());
  for (const std::string& name : kFigures) {
    INFO(name);
    CHECK(fs::file_size(figures / name) > 0);
    CHECK(is_png(figures / name));
  }
  // Nothing but the pngs: render_gnuplot's script and temporary png are gone.
  CHECK(std::distance(fs::directory_iterator(figures), fs::directory_iterator()) == 4);
}

TEST_CASE("plot_hubo_figures names the file and the column a trajectory lacks, and draws nothing", "[hubo]") {
  TempDir dir("nopitch");
  write(dir.path / "trials.csv", trials_csv(true));
  const fs::path trajectory = dir.path / "eval-1.csv";
  write(trajectory, trajectory_csv("pitch_deg"));
  std::string error;
  CHECK_FALSE(plot_hubo_figures(dir.path / "trials.csv", trajectory, dir.path / "figures", "t", &error));
  CHECK_THAT(error, Catch::Contains("pitch_deg") && Catch::Contains(trajectory.string()));
  CHECK_FALSE(fs::exists(dir.path / "figures"));
}

TEST_CASE("plot_hubo_figures names a missing or empty file", "[hubo]") {
  TempDir dir("missing");
  const fs::path trials = dir.path / "trials.csv", trajectory = dir.path / "eval-1.csv";
  write(trajectory, trajectory_csv());
  std::string error;
  CHECK_FALSE(plot_hubo_figures(trials, trajectory, dir.path / "figures", "t", &error));
  CHECK_THAT(error, Catch::Contains(trials.string()) && Catch::Contains("missing"));

  write(trials, "# only a comment\n");
  CHECK_FALSE(plot_hubo_figures(trials, trajectory, dir.path / "figures", "t", &error));
  CHECK_THAT(error, Catch::Contains(trials.string()) && Catch::Contains("empty"));

  write(trials, trials_csv(true));
  fs::remove(trajectory);
  CHECK_FALSE(plot_hubo_figures(trials, trajectory, dir.path / "figures", "t", &error));
  CHECK_THAT(error, Catch::Contains(trajectory.string()) && Catch::Contains("missing"));
  CHECK_FALSE(fs::exists(dir.path / "figures"));
}
