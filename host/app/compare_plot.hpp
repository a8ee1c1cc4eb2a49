#pragma once
// compare.png: what a reader of `hostd compare` looks at first. Per learner, the mean over seeds of
// the smoothed training return with a min-max band, against env steps and (second panel) against
// wall time; the solved line; each run's final evaluation as a marker.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace gaitlab::host {

struct RunOutcome;

// One seed's training returns as (x, return) in log order, x increasing (env steps or wall s).
using Series = std::vector<std::pair<double, double>>;

struct BandPoint {
  double x = 0.0;
  double mean = 0.0;  // over the seeds that have logged something by x
  double lo = 0.0;
  double hi = 0.0;
};

// The band over seeds on `points` x values spread evenly over (0, largest x of any seed]. A seed's
// value at x is the mean of its returns in the last `window_fraction` of that range up to x, or,
// when none falls there, its latest return before x (a learner that logs once a generation stays
// visible); a seed that has logged nothing by x is left out at x. Empty when no seed has a point.
std::vector<BandPoint> seed_band(const std::vector<Series>& seeds, int points, double window_fraction);

// The series a log.jsonl gives: x is "total_steps" (by_wall false) or "wall_s" (true).
Series series_from_log(const std::vector<nlohmann::json>& log, bool by_wall);

// Draws compare.png in `dir` from the runs' log.jsonl files (dir/<learner>-seed<k>/). False, with the
// reason in `error`, when gnuplot fails or no run logged anything.
bool plot_compare(const std::filesystem::path& dir, const std::vector<std::string>& learners,
                  const std::vector<RunOutcome>& runs, const std::string& task, double threshold, std::string* error);

}  // namespace gaitlab::host
