#pragma once
// Policies a learner must beat to prove it learned anything (hostd eval --baseline NAME): on the
// Mega's 12 actions (joint j +10 steps = j, -10 steps = j + 6; host/env/mega_balance.hpp)
//   random       uniform random actions
//   alternate-J  joint J +10, -10, +10, ... (J = 0..5): the blind policy that scored the
//                old mega-balance's maximum
//   gait-hips    a fixed gait of one joint pair: both hips +10, then both -10 (L+, R+, L-, R-),
//   gait-knees   moving every step, never undoing a move, never drifting: on the undisturbed rig
//   gait-ankles  these score the task's maximum blind
//   lean         scripted, not blind: leans against the tilt the accelerometer shows (the hips
//                toward level, 10 steps a move) and runs gait-hips while level
// Blind ones ignore the observation; each is a fresh Actor per episode, seeded.
#include <string>
#include <vector>

#include "host/learn/evaluate.hpp"

namespace gaitlab::host {

// The names above, in that order.
const std::vector<std::string>& mega_baseline_names();

// Throws ConfigError naming an unknown baseline (and listing the known ones), or a task whose
// actions are not the Mega's 12.
ActorFactory mega_baseline(const std::string& name, const EnvSpec& spec, uint64_t seed);

}  // namespace gaitlab::host
