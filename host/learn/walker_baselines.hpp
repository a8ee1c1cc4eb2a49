#pragma once
// What a walker learner must beat (hostd eval --baseline NAME --task walker|walker-ode), on the
// walkers' 24 observations and 4 torques in [-1, 1]:
//   zero        no torque: the walker collapses where it stands
//   random      uniform random torques, seeded per episode (by seed and the first observation)
//   hold-pose   the PD controller that holds the initial pose (hold_pose.hpp)
//   heuristic   Gymnasium's own scripted gait from bipedal_walker.py (gymnasium_heuristic.hpp)
// Each is a fresh Actor per episode.
#include <string>
#include <vector>

#include "host/learn/evaluate.hpp"

namespace gaitlab::host {

const std::vector<std::string>& walker_baseline_names();

// Throws ConfigError naming an unknown baseline (listing the known ones), or a task whose spec is
// not the walkers' 24 observations and 4 continuous actions.
ActorFactory walker_baseline(const std::string& name, const EnvSpec& spec, uint64_t seed);

}  // namespace gaitlab::host
