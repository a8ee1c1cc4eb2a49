#include "host/app/compare_plot.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>

#include "host/app/compare.hpp"
#include "host/run/log_keys.hpp"
#include "host/run/run_dir.hpp"

namespace gaitlab::host {

namespace fs = std::filesystem;

std::vector<BandPoint> seed_band(const std::vector<Series>& seeds, int points, double window_fraction) {
  double x_max = 0.0;
  for (const Series& s : seeds) {
    for (const auto& [x, y] : s) x_max = std::max(x_max, x);
  }
  std::vector<BandPoint> band;
  if (x_max <= 0.0 || points < 1) return band;
  const double window = window_fraction * x_max;
  for (int k = 1; k <= points; ++k) {
    const double x = x_max * k / points;
    std::vector<double> values;
    for (const Series& s : seeds) {
      double sum = 0.0, latest = 0.0;
      int in_window = 0;
      bool any = false;
      for (const auto& [xi, yi] : s) {
        if (xi > x) break;
        any = true;
        latest = yi;
        if (xi > x - window) {
          sum += yi;
          ++in_window;
        }
      }
      if (any) values.push_back(in_window > 0 ? sum / in_window : latest);
    }
    if (values.empty()) continue;
    BandPoint p;
    p.x = x;
    for (double v : values) p.mean += v;
    p.mean /= static_cast<double>(values.size());
    p.lo = *std::min_element(values.begin(), values.end());
    p.hi = *std::max_element(values.begin(), values.end());
    band.push_back(p);
  }
  return band;
}

Series series_from_log(const std::vector<nlohmann::json>& log, bool by_wall) {
  Series s;
  for (const nlohmann::json& line : log) {
    const double x = by_wall ? line.value("wall_s", 0.0) : static_cast<double>(line.value("total_steps", int64_t{0}));
    s.emplace_back(x, logged_return(line, 0.0));
  }
  return s;
}

bool plot_compare(const fs::path& dir, const std::vector<std::string>& learners, const std::vector<RunOutcome>& runs,
                  const std::string& task, double threshold, std::string* error) {
  constexpr int kPoints = 100;
  constexpr double kWindow = 0.05;  // of the x range: smooths DQN's per-episode noise, keeps its trend
  std::vector<fs::path> tables;
  std::string panels[2];
  bool any = false;
  for (size_t k = 0; k < learners.size(); ++k) {
    std::vector<Series> by_steps, by_wall;
    const fs::path markers = dir / ("compare-" + learners[k] + "-eval.dat");
    std::ofstream marks(markers);
    for (const RunOutcome& r : runs) {
      if (r.learner != learners[k]) continue;
      const auto log = read_jsonl(dir / (r.learner + "-seed" + std::to_string(r.seed)) / "log.jsonl");
      by_steps.push_back(series_from_log(log, false));
      by_wall.push_back(series_from_log(log, true));
      marks << r.steps << ' ' << r.wall_s << ' ' << r.eval.mean_return << '\n';
    }
    tables.push_back(markers);
    const std::string colour = " lc " + std::to_string(k + 1);
    for (int panel = 0; panel < 2; ++panel) {
      const std::vector<BandPoint> band = seed_band(panel == 0 ? by_steps : by_wall, kPoints, kWindow);
      if (band.empty()) continue;
      any = true;
      const fs::path table = dir / ("compare-" + learners[k] + (panel == 0 ? "-steps" : "-wall") + ".dat");
      std::ofstream out(table);
      for (const BandPoint& p : band) out << p.x << ' ' << p.mean << ' ' << p.lo << ' ' << p.hi << '\n';
      tables.push_back(table);
      std::string& plot = panels[panel];
      plot += (plot.empty() ? "" : ", ") + gnuplot_quoted(table.string()) +
              " using 1:3:4 with filledcurves fs transparent solid 0.15 noborder" + colour + " notitle, " +
              gnuplot_quoted(table.string()) + " using 1:2 with lines lw 2" + colour + " title " +
              gnuplot_quoted(learners[k]) + ", " + gnuplot_quoted(markers.string()) + " using " +
              (panel == 0 ? "1" : "2") + ":3 with points pt 7 ps 1.3" + colour + " notitle";
    }
  }
  std::error_code ec;
  if (!any) {
    for (const auto& t : tables) fs::remove(t, ec);
    if (error) *error = "no run logged a training return";
    return false;
  }
  const std::string title = "hostd compare: " + task + ". Lines: mean over seeds of the smoothed training return, " +
                            "band: min to max over seeds; dots: each run's final evaluation; dashed: solved (" +
                            fixed(threshold, 0) + ")";
  // The offset keeps the solved line off the frame and below the one-row key.
  std::string script = "set multiplot layout 1,2 title " + gnuplot_quoted(title) + " font ',10'\n" +
                       "set grid\nset key top left horizontal\nset offsets graph 0, graph 0, graph 0.15, graph 0\n"
                       "set ylabel 'training return'\n";
  const char* xlabels[2] = {"env steps", "wall time, s"};
  for (int panel = 0; panel < 2; ++panel) {
    if (panel == 1) script += "unset key\n";  // the same learners, the same colours
    script += std::string("set xlabel '") + xlabels[panel] + "'\nplot " + panels[panel] + ", " + fixed(threshold, 1) +
              " with lines dt 2 lc 'black' notitle\n";
  }
  script += "unset multiplot\n";
  const bool ok = render_gnuplot(dir / "compare.png", script, error, 1500, 560);
  for (const auto& t : tables) fs::remove(t, ec);
  return ok;
}

}  // namespace gaitlab::host
