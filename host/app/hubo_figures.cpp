#include "host/app/hubo_figures.hpp"

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

#include "host/run/run_dir.hpp"

namespace gaitlab::host {

namespace fs = std::filesystem;

namespace {

bool fail(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) {
    const size_t b = f.find_first_not_of(" \t\r");
    fields.push_back(b == std::string::npos ? "" : f.substr(b, f.find_last_not_of(" \t\r") - b + 1));
  }
  return fields;
}

struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

// The header (first line not starting with '#') and the rows after it; with `all_rows` false only
// the first row, which is all a trajectory's check needs (a long episode is megabytes).
std::optional<Csv> read_csv(const fs::path& path, bool all_rows, std::string* error) {
  if (!fs::is_regular_file(path)) {
    fail(error, path.string() + " is missing (or not a regular file)");
    return std::nullopt;
  }
  std::ifstream in(path);
  if (!in) {
    fail(error, "cannot read " + path.string());
    return std::nullopt;
  }
  Csv csv;
  bool header = false;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (!header) {
      csv.columns = split_fields(line);
      header = true;
      continue;
    }
    csv.rows.push_back(split_fields(line));
    if (!all_rows) break;
  }
  if (!header) {
    fail(error, path.string() + " is empty: no header line");
    return std::nullopt;
  }
  if (csv.rows.empty()) {
    fail(error, path.string() + " has a header but no rows");
    return std::nullopt;
  }
  return csv;
}

// Checked here rather than left to gnuplot, which only warns about an unknown column name and then
// draws an empty panel or fails with "all points y value undefined", naming neither file nor column.
bool has_columns(const Csv& csv, const fs::path& path, const std::string& png, const std::vector<std::string>& needed,
                 std::string* error) {
  for (const std::string& name : needed) {
    if (std::find(csv.columns.begin(), csv.columns.end(), name) == csv.columns.end()) {
      return fail(error, path.string() + " has no column '" + name + "', which " + png + " plots");
    }
  }
  return true;
}

std::string line(const std::string& file, const std::string& x, const std::string& y, const std::string& style) {
  return file + " using \"" + x + "\":\"" + y + "\" with " + style + " title " + gnuplot_quoted(y);
}

const std::string kPreamble = "set datafile separator ','\nset datafile commentschars '#'\nset grid\n";

}  // namespace

bool plot_hubo_figures(const fs::path& trials_csv, const fs::path& trajectory_csv, const fs::path& out_dir,
                       const std::string& title, std::string* error) {
  const std::vector<std::string> parameter_cols = {"trial", "success", "sway_m", "final_velocity_mps"};
  const std::vector<std::string> posture_cols = {"t", "roll_deg", "pitch_deg"};
  const std::vector<std::string> com_cols = {"t", "com_y", "ref_torso_y", "com_x", "ref_torso_x"};
  const std::vector<std::string> feet_cols = {"t",        "l_sole_z", "r_sole_z",     "ref_l_sole_z", "ref_r_sole_z",
                                              "l_sole_x", "r_sole_x", "ref_l_sole_x", "ref_r_sole_x"};
  // Every check before the first png: a bad trajectory must not leave a fresh parameter.png beside
  // stale posture, com and feet figures from an earlier call.
  const std::optional<Csv> trials = read_csv(trials_csv, true, error);
  if (!trials || !has_columns(*trials, trials_csv, "parameter.png", parameter_cols, error)) return false;
  const std::optional<Csv> trajectory = read_csv(trajectory_csv, false, error);
  if (!trajectory || !has_columns(*trajectory, trajectory_csv, "posture.png", posture_cols, error) ||
      !has_columns(*trajectory, trajectory_csv, "com.png", com_cols, error) ||
      !has_columns(*trajectory, trajectory_csv, "feet.png", feet_cols, error)) {
    return false;
  }
  // hubo-step has no sagittal agent, so its velocity column is all 0: a y2 axis for a flat zero
  // line would only be clutter.
  const size_t v_col = static_cast<size_t>(
      std::find(trials->columns.begin(), trials->columns.end(), "final_velocity_mps") - trials->columns.begin());
  const bool has_velocity = std::any_of(trials->rows.begin(), trials->rows.end(), [&](const auto& row) {
    return v_col < row.size() && std::strtod(row[v_col].c_str(), nullptr) != 0.0;
  });

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return fail(error, "cannot create " + out_dir.string() + ": " + ec.message());

  const std::string tr = gnuplot_quoted(trials_csv.string());
  std::string parameter = kPreamble + "set title " + gnuplot_quoted(title + ": learned parameters against trials") +
                          "\nset xlabel 'trial'\nset ylabel 'sway_m: sway Y at the first step, m'\n";
  if (has_velocity) {
    parameter += "set ytics nomirror\nset y2tics\nset y2label 'final_velocity_mps: velocity at the first step, m/s'\n";
  }
  // The success markers sit on the sway line so a reader sees which sways walked; the velocity goes
  // first so that its line does not hide them. The key goes below: trials fill the whole width.
  parameter += "set key below horizontal\nplot ";
  if (has_velocity) {
    parameter += line(tr, "trial", "final_velocity_mps", "linespoints pt 5 ps 0.6 lc 2") + " axes x1y2, ";
  }
  parameter += line(tr, "trial", "sway_m", "lines lw 2 lc 1") + ", " + tr +
               " using \"trial\":(column(\"success\") == 1 ? column(\"sway_m\") : NaN)"
               " with points pt 7 ps 1.4 lc 1 title 'success', " +
               tr + " using \"trial\":(column(\"success\") == 1 ? NaN : column(\"sway_m\"))"
               " with points pt 6 ps 1.4 lc 1 title 'failure'\n";

  const std::string tj = gnuplot_quoted(trajectory_csv.string());
  const std::string posture = kPreamble + "set title " +
                              gnuplot_quoted(title + ": torso roll and pitch against time (evaluation episode)") +
                              "\nset xlabel 't, s'\nset ylabel 'angle, deg'\nplot " +
                              line(tj, "t", "roll_deg", "lines lw 2 lc 1") + ", " +
                              line(tj, "t", "pitch_deg", "lines lw 2 lc 2") + "\n";

  // Measured solid, the walking pattern's reference dashed (for a foot, in that foot's colour): the
  // gap between them is how far the robot strayed from the plan.
  const std::string com =
      kPreamble + "set multiplot layout 2,1 title " +
      gnuplot_quoted(title + ": centre of mass beside the pattern's torso (evaluation episode)") +
      "\nset xlabel 't, s'\nset ylabel 'y, m'\nplot " + line(tj, "t", "com_y", "lines lw 2 lc 1") + ", " +
      line(tj, "t", "ref_torso_y", "lines lw 2 dt 2 lc 2") + "\nset ylabel 'x, m'\nplot " +
      line(tj, "t", "com_x", "lines lw 2 lc 1") + ", " + line(tj, "t", "ref_torso_x", "lines lw 2 dt 2 lc 2") +
      "\nunset multiplot\n";
  const std::string feet =
      kPreamble + "set multiplot layout 2,1 title " +
      gnuplot_quoted(title + ": feet beside the pattern's soles (evaluation episode)") +
      "\nset xlabel 't, s'\nset ylabel 'sole z, m'\nplot " + line(tj, "t", "l_sole_z", "lines lw 2 lc 1") + ", " +
      line(tj, "t", "r_sole_z", "lines lw 2 lc 2") + ", " + line(tj, "t", "ref_l_sole_z", "lines dt 2 lc 1") + ", " +
      line(tj, "t", "ref_r_sole_z", "lines dt 2 lc 2") + "\nset ylabel 'sole x, m'\nplot " +
      line(tj, "t", "l_sole_x", "lines lw 2 lc 1") + ", " + line(tj, "t", "r_sole_x", "lines lw 2 lc 2") + ", " +
      line(tj, "t", "ref_l_sole_x", "lines dt 2 lc 1") + ", " + line(tj, "t", "ref_r_sole_x", "lines dt 2 lc 2") +
      "\nunset multiplot\n";

  try {  // render_gnuplot throws when it cannot write its script; this function reports instead
    return render_gnuplot(out_dir / "parameter.png", parameter, error) &&
           render_gnuplot(out_dir / "posture.png", posture, error) &&
           render_gnuplot(out_dir / "com.png", com, error, 900, 800) &&
           render_gnuplot(out_dir / "feet.png", feet, error, 900, 800);
  } catch (const std::exception& e) {
    return fail(error, e.what());
  }
}

}  // namespace gaitlab::host
