#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "sim/mega/push_schedule.hpp"

using gaitlab::sim::MegaPushParams;
using gaitlab::sim::PushSchedule;

namespace {

constexpr double kDt = 0.001;

// The force every millisecond for `seconds`.
std::vector<double> trace(const MegaPushParams& p, uint64_t seed, double seconds) {
  PushSchedule s(p, seed);
  std::vector<double> f;
  for (int i = 0; i < static_cast<int>(seconds / kDt); ++i) f.push_back(s.force_n(i * kDt));
  return f;
}

MegaPushParams enabled() {
  MegaPushParams p;
  p.enabled = true;
  return p;
}

}  // namespace

TEST_CASE("a disabled schedule never pushes") {
  for (double f : trace(MegaPushParams{}, 1, 60.0)) REQUIRE(f == 0.0);
}

TEST_CASE("pushes come after the first quiet time, each rising, holding and falling, with quiet gaps between") {
  const MegaPushParams p = enabled();
  const std::vector<double> f = trace(p, 3, 120.0);
  for (size_t i = 0; i < static_cast<size_t>(p.first_s / kDt); ++i) REQUIRE(f[i] == 0.0);
  // Walk the pushes: each starts from zero, peaks within the magnitude bounds, and never changes
  // faster than its ramp allows; between two pushes the force is zero for at least gap_min_s.
  int pushes = 0;
  int positive = 0;
  size_t i = 0;
  const double max_slope = p.force_max_n / p.ramp_s * kDt * 1.0001;
  while (i < f.size()) {
    while (i < f.size() && f[i] == 0.0) ++i;
    const size_t start = i;
    double peak = 0.0;
    while (i < f.size() && f[i] != 0.0) {
      if (i > start) REQUIRE(std::abs(f[i] - f[i - 1]) <= max_slope);
      if (std::abs(f[i]) > std::abs(peak)) peak = f[i];
      ++i;
    }
    if (i >= f.size()) break;  // a push cut off by the end of the trace
    ++pushes;
    positive += peak > 0 ? 1 : 0;
    CHECK(std::abs(peak) >= p.force_min_n * 0.999);
    CHECK(std::abs(peak) <= p.force_max_n);
    const double length_s = (i - start) * kDt;
    CHECK(length_s >= 2 * p.ramp_s + p.hold_min_s - 0.01);
    CHECK(length_s <= 2 * p.ramp_s + p.hold_max_s + 0.01);
    size_t quiet = i;
    while (quiet < f.size() && f[quiet] == 0.0) ++quiet;
    if (quiet < f.size()) CHECK((quiet - i) * kDt >= p.gap_min_s - 0.01);
  }
  CHECK(pushes >= 10);
  // Forward and backward both happen: a policy cannot lean one way in advance.
  CHECK(positive > 0);
  CHECK(positive < pushes);
}

TEST_CASE("equal seeds push alike, other seeds otherwise") {
  const MegaPushParams p = enabled();
  CHECK(trace(p, 7, 30.0) == trace(p, 7, 30.0));
  CHECK(trace(p, 7, 30.0) != trace(p, 8, 30.0));
}
