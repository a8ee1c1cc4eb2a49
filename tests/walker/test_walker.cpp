#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "host/env/walker_task.hpp"
#include "host/learn/hold_pose.hpp"
#include "sim/walker/walker_model.hpp"

using gaitlab::host::StepResult;
using gaitlab::host::OdeWalkerTask;
using gaitlab::host::WalkerTaskConfig;
using gaitlab::host::hold_pose;
using gaitlab::sim::WalkerModel;

namespace {

// A hand-written walking controller in the spirit of Gymnasium's BipedalWalkerHeuristics: lift one
// leg forward, put it down, push off with the other, swap; plus hull-angle and bounce damping.
class HeuristicGait {
 public:
  std::vector<float> act(const std::vector<float>& s) {
    constexpr double kSpeed = 0.29, kSupportKnee = 0.1, kNone = -9.0;
    const size_t mb = 4 + 5 * static_cast<size_t>(moving_), sb = 4 + 5 * static_cast<size_t>(1 - moving_);
    double hip_t[2] = {kNone, kNone}, knee_t[2] = {kNone, kNone};
    if (phase_ == 0) {
      hip_t[moving_] = 1.1;
      knee_t[moving_] = -0.6;
      support_knee_ += s[2] > kSpeed ? 0.06 : 0.03;
      support_knee_ = std::min(support_knee_, kSupportKnee);
      knee_t[1 - moving_] = support_knee_;
      if (s[sb] < 0.10) phase_ = 1;
    }
    if (phase_ == 1) {
      hip_t[moving_] = 0.1;
      knee_t[moving_] = kSupportKnee;
      knee_t[1 - moving_] = support_knee_;
      if (s[mb + 4] > 0) {
        phase_ = 2;
        support_knee_ = std::min<double>(s[mb + 2], kSupportKnee);
      }
    }
    if (phase_ == 2) {
      knee_t[moving_] = support_knee_;
      knee_t[1 - moving_] = 1.0;
      if (s[sb + 2] > 0.88 || s[2] > 1.2 * kSpeed) {
        phase_ = 0;
        moving_ = 1 - moving_;
      }
    }
    double a[4] = {0, 0, 0, 0};
    for (int leg = 0; leg < 2; ++leg) {
      const size_t b = 4 + 5 * static_cast<size_t>(leg);
      // Targets of exactly 0 count as "none", as in the reference heuristic.
      if (hip_t[leg] != kNone && hip_t[leg] != 0) a[2 * leg] = 0.9 * (hip_t[leg] - s[b]) - 0.25 * s[b + 1];
      if (knee_t[leg] != kNone && knee_t[leg] != 0) a[2 * leg + 1] = 4.0 * (knee_t[leg] - s[b + 2]) - 0.25 * s[b + 3];
      a[2 * leg] -= 0.9 * (0 - s[0]) - 1.5 * s[1];
      a[2 * leg + 1] -= 15.0 * s[3];
    }
    std::vector<float> out(4);
    for (size_t i = 0; i < 4; ++i) out[i] = static_cast<float>(std::clamp(0.5 * a[i], -1.0, 1.0));
    return out;
  }

 private:
  int phase_ = 0, moving_ = 0;
  double support_knee_ = 0.1;
};

std::vector<float> random_action(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  return {u(rng), u(rng), u(rng), u(rng)};
}

// Observations of `steps` random-action steps (resets included) from a task seeded `seed`.
std::vector<std::vector<float>> random_rollout(uint64_t seed, int steps) {
  OdeWalkerTask task(seed);
  std::mt19937_64 rng(seed);
  std::vector<std::vector<float>> out;
  out.push_back(task.reset());
  for (int i = 0; i < steps; ++i) {
    const StepResult r = task.step(random_action(rng));
    out.push_back(r.obs);
    if (r.terminated || r.truncated) out.push_back(task.reset());
  }
  return out;
}

}  // namespace

TEST_CASE("walker-ode has BipedalWalker-v3's spec under its own name") {
  OdeWalkerTask task(1);
  CHECK(task.spec().name == "walker-ode");
  CHECK(task.spec().obs_dim == 24);
  CHECK(task.spec().action_dim == 4);
  CHECK(task.spec().action_count == 0);
  CHECK(task.spec().solved_return == 300.0);
}

TEST_CASE("observation at reset has the reference layout and scales") {
  OdeWalkerTask task(3);
  const auto s = task.reset();
  const auto& m = task.model();
  REQUIRE(s.size() == 24);
  CHECK(std::fabs(s[0]) < 0.05);  // hull angle about level
  CHECK(s[0] == Approx(m.hull_angle()).margin(1e-6));
  CHECK(s[4] == Approx(m.joint_angle(0)).margin(1e-6));
  CHECK(s[6] == Approx(m.joint_angle(1) + 1.0).margin(1e-6));
  CHECK(s[9] == Approx(m.joint_angle(2)).margin(1e-6));
  CHECK(s[11] == Approx(m.joint_angle(3) + 1.0).margin(1e-6));
  for (size_t c : {8u, 13u}) CHECK((s[c] == 0.0f || s[c] == 1.0f));
  for (size_t i = 14; i < 24; ++i) {
    CHECK(s[i] >= 0.0f);
    CHECK(s[i] <= 1.0f);
  }
  // Ray 0 points straight down at the flat start pad: its fraction is the hull origin's height.
  const double expected = (m.hull_y() - WalkerModel::kTerrainHeight) / WalkerModel::kLidarRange;
  CHECK(s[14] == Approx(expected).margin(1e-4));
  // Rays tilt forward, so over the flat pad each one is longer than the last until out of range.
  CHECK(s[15] > s[14]);
  CHECK(s[23] == 1.0f);
}

// A zero action leaves the motors limp (torque limit 80 * |a| = 0, as in Gymnasium), so the walker
// folds at the knees and falls within about 100 steps; standing needs a controller.
TEST_CASE("holding the pose keeps the walker standing and upright for 100 steps") {
  OdeWalkerTask task(5);
  auto s = task.reset();
  const double y0 = task.model().hull_y();
  for (int i = 0; i < 100; ++i) {
    const StepResult r = task.step(hold_pose(s));
    REQUIRE_FALSE(r.terminated);
    REQUIRE_FALSE(r.fell);
    s = r.obs;
    REQUIRE(std::fabs(s[0]) < 0.1);
  }
  CHECK(s[8] + s[13] >= 1.0f);  // on its feet
  CHECK(task.model().hull_y() > y0 - 0.1);
}

TEST_CASE("the model stays planar over 1600 random steps") {
  OdeWalkerTask task(9);
  std::mt19937_64 rng(9);
  task.reset();
  double worst = 0.0;
  for (int i = 0; i < 1600; ++i) {
    const StepResult r = task.step(random_action(rng));
    worst = std::max(worst, task.model().off_plane_error());
    if (r.terminated || r.truncated) task.reset();
  }
  CHECK(worst < 1e-9);
}

TEST_CASE("hip and knee limits hold under random actions") {
  OdeWalkerTask task(13);
  std::mt19937_64 rng(13);
  task.reset();
  constexpr double kTolerance = 0.08;  // ODE's stops are stiff but not rigid under 80 Nm motors
  double lo[4] = {9, 9, 9, 9}, hi[4] = {-9, -9, -9, -9};
  for (int i = 0; i < 3000; ++i) {
    const StepResult r = task.step(random_action(rng));
    for (int j = 0; j < 4; ++j) {
      lo[j] = std::min(lo[j], task.model().joint_angle(j));
      hi[j] = std::max(hi[j], task.model().joint_angle(j));
    }
    if (r.terminated || r.truncated) task.reset();
  }
  for (int j : {0, 2}) {
    CHECK(lo[j] >= WalkerModel::kHipLo - kTolerance);
    CHECK(hi[j] <= WalkerModel::kHipHi + kTolerance);
  }
  for (int j : {1, 3}) {
    CHECK(lo[j] >= WalkerModel::kKneeLo - kTolerance);
    CHECK(hi[j] <= WalkerModel::kKneeHi + kTolerance);
  }
  // Random actions do reach the limits, so the bounds above were actually exercised.
  CHECK(hi[0] > WalkerModel::kHipHi - 0.2);
  CHECK(lo[1] < WalkerModel::kKneeLo + 0.2);
}

TEST_CASE("a fall gives -100, terminates and counts as fell") {
  OdeWalkerTask task(17);
  task.reset();
  // Both hips driven forward and both knees folded: the walker sits down on its hull.
  StepResult r;
  int steps = 0;
  for (; steps < 500; ++steps) {
    r = task.step({1.0f, -1.0f, 1.0f, -1.0f});
    if (r.terminated) break;
    CHECK(r.reward > -100.0);
  }
  REQUIRE(r.terminated);
  CHECK(r.fell);
  CHECK(r.reward == -100.0);
  CHECK_FALSE(r.truncated);
  CHECK_THROWS_AS(task.step({0, 0, 0, 0}), std::logic_error);
}

TEST_CASE("the same seed gives the identical observation sequence and another seed does not") {
  const auto a = random_rollout(42, 400);
  const auto b = random_rollout(42, 400);
  const auto c = random_rollout(43, 400);
  CHECK(a == b);
  CHECK(a != c);
  OdeWalkerTask t1(42), t2(43);
  t1.reset();
  t2.reset();
  CHECK(t1.model().terrain_y() != t2.model().terrain_y());
  // The start pad is flat and at the reference height on every terrain.
  for (int i = 0; i <= WalkerModel::kTerrainStartpad; ++i) {
    CHECK(t1.model().terrain_y()[static_cast<size_t>(i)] == Approx(WalkerModel::kTerrainHeight));
  }
}

TEST_CASE("walkers stepping in parallel threads give the same results as serial runs") {
  const std::vector<uint64_t> seeds = {101, 102, 103};
  std::vector<std::vector<std::vector<float>>> serial, parallel(seeds.size());
  for (uint64_t s : seeds) serial.push_back(random_rollout(s, 500));
  std::vector<std::thread> threads;
  for (size_t i = 0; i < seeds.size(); ++i) {
    threads.emplace_back([&parallel, &seeds, i] { parallel[i] = random_rollout(seeds[i], 500); });
  }
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < seeds.size(); ++i) CHECK(parallel[i] == serial[i]);
}

TEST_CASE("a hand-made gait moves the walker forward and earns positive shaping reward") {
  OdeWalkerTask task(7);
  auto s = task.reset();
  const double x0 = task.model().hull_x();
  HeuristicGait gait;
  double ret = 0.0;
  for (int i = 0; i < 400; ++i) {
    const StepResult r = task.step(gait.act(s));
    REQUIRE_FALSE(r.terminated);
    ret += r.reward;
    s = r.obs;
  }
  CHECK(task.model().hull_x() - x0 > 10.0);
  CHECK(ret > 50.0);
}

TEST_CASE("the hand-made gait scores near the solved threshold over a full episode") {
  // The ODE model forgives balance errors: this controller walks the whole terrain here, while
  // Gymnasium's own heuristic falls on 18 of 20 seeds of BipedalWalker-v3 (and of `walker`,
  // tests/box2d_walker). That gap is why `walker-ode` is not the benchmark (issue 12).
  OdeWalkerTask task(7);
  auto s = task.reset();
  HeuristicGait gait;
  double ret = 0.0;
  StepResult r;
  do {
    r = task.step(gait.act(s));
    ret += r.reward;
    s = r.obs;
  } while (!r.terminated && !r.truncated);
  CHECK_FALSE(r.fell);
  CHECK(ret > 250.0);
}
