#pragma once
// Micro-benchmarks whose numbers the SPEC's "faster than the Python stack" goal is judged by.
#include <nlohmann/json.hpp>

namespace gaitlab::host {

// Runs DQN gradient steps for about `seconds` of wall time: the seed-002 network (6-24-18-14-12),
// batch 64 sampled from a 100 000-transition buffer of random transitions, Adam, Smooth L1, a target
// network synced every 500 updates - the per-update work of a PyTorch DQN. Returns
// {"bench":"dqn-update","updates_per_s":..,"updates":..,"seconds":..,"batch":64,"buffer":100000,
//  "network":"6-24-18-14-12"}.
nlohmann::json bench_dqn_update(double seconds);

}  // namespace gaitlab::host
