#include "host/app/hubo_runs.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "host/app/hubo_figures.hpp"
#include "host/config/config_error.hpp"
#include "host/learn/bench.hpp"
#include "host/run/log_keys.hpp"
#include "host/run/run_context.hpp"
#include "sim/humanoid/walking_controller.hpp"

namespace gaitlab::host {
namespace fs = std::filesystem;

namespace {

constexpr const char* kSides[2] = {"l_", "r_"};

std::string number(double x) {
  if (!std::isfinite(x)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

nlohmann::json trial_metrics(const HuboTrialReport& r, const HuboLearner& learner) {
  return {{"hubo/success", r.success},
          {"hubo/sway_m", r.sway_m},
          {"hubo/final_velocity_mps", r.final_velocity_mps},
          {"hubo/max_roll_deg", r.max_roll_deg},
          {"hubo/max_pitch_deg", r.max_pitch_deg},
          {"hubo/worst_placement_m", r.worst_placement_m},
          {"hubo/explored", r.explored},
          {"hubo/converged", learner.converged()},
          {"charts/epsilon_coronal", learner.coronal_epsilon()},
          {"charts/epsilon_sagittal", learner.sagittal_epsilon()}};
}

}  // namespace

TrajectoryWriter::TrajectoryWriter(const fs::path& path, const HuboWalk& walk, const std::string& task)
    : path_(path), tmp_(path.string() + ".tmp"), every_(walk.config().trajectory_every_ticks) {
  fs::create_directories(path.parent_path());
  out_.open(tmp_, std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot write " + tmp_.string());
  const sim::HumanoidDescription& d = walk.description();
  std::vector<std::string> bodies = {"torso"};
  for (int side = 0; side < sim::kLegs; ++side) {
    for (int j = 0; j < sim::kLegJoints; ++j) bodies.push_back(d.link(side, j).name);
  }
  out_ << "# gaitlab humanoid trajectory v1\n# robot " << d.robot_name << "\n# task " << task << "\n# step_length_m "
       << walk.config().step_length_m << "\n# dt_s " << walk.model().config().dt << "\n# every_ticks " << every_
       << "\n# bodies";
  for (const auto& b : bodies) out_ << ' ' << b;
  out_ << "\nt,step";
  for (const auto& b : bodies) {
    for (const char* c : {"_x", "_y", "_z", "_qw", "_qx", "_qy", "_qz"}) out_ << ',' << b << c;
  }
  for (const char* s : kSides) {
    for (int j = 0; j < sim::kLegJoints; ++j) out_ << ",q_" << s << sim::leg_joint_name(j);
  }
  for (const char* s : {"l", "r"}) {
    for (const char* c : {"fx", "fy", "fz", "tx", "ty", "tz"}) out_ << ",ft_" << s << '_' << c;
  }
  out_ << ",zmp_x,zmp_y,com_x,com_y,com_z,roll_deg,pitch_deg";
  for (const char* s : kSides) out_ << ',' << s << "sole_x," << s << "sole_y," << s << "sole_z";
  out_ << ",l_contact,r_contact,ref_torso_x,ref_torso_y,ref_torso_z";
  for (const char* s : kSides) out_ << ",ref_" << s << "sole_x,ref_" << s << "sole_y,ref_" << s << "sole_z";
  out_ << '\n';
}

void TrajectoryWriter::operator()(const sim::HumanoidModel& m, const sim::gait::PatternSample& p, int step) {
  if (ticks_++ % every_ != 0) return;
  std::string row = number(m.time()) + ',' + std::to_string(step);
  auto pose = [&](const Eigen::Isometry3d& x) {
    const Eigen::Quaterniond q(x.linear());
    for (double v : {x.translation().x(), x.translation().y(), x.translation().z(), q.w(), q.x(), q.y(), q.z()}) {
      row += ',' + number(v);
    }
  };
  auto vec = [&](const Eigen::Vector3d& v) { row += ',' + number(v.x()) + ',' + number(v.y()) + ',' + number(v.z()); };
  pose(m.torso_pose());
  for (int side = 0; side < sim::kLegs; ++side) {
    for (int j = 0; j < sim::kLegJoints; ++j) pose(m.link_pose(side, j));
  }
  for (double q : m.joint_angles()) row += ',' + number(q);
  for (int side = 0; side < sim::kLegs; ++side) {
    vec(m.ankle_wrench(side).force);
    vec(m.ankle_wrench(side).torque);
  }
  const auto zmp = m.zmp();
  row += ',' + number(zmp ? zmp->x() : NAN) + ',' + number(zmp ? zmp->y() : NAN);
  vec(m.center_of_mass());
  const sim::ImuReading imu = m.imu();
  row += ',' + number(imu.roll * kRadToDeg) + ',' + number(imu.pitch * kRadToDeg);
  for (int side = 0; side < sim::kLegs; ++side) vec(m.sole_pose(side).translation());
  row += std::string(",") + (m.foot_contact(0) ? "1" : "0") + ',' + (m.foot_contact(1) ? "1" : "0");
  vec(p.torso);
  vec(p.sole[0]);
  vec(p.sole[1]);
  out_ << row << '\n';
}

void TrajectoryWriter::finish() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok) throw std::runtime_error("cannot write " + tmp_.string() + " (is the disk full?)");
  fs::rename(tmp_, path_);
}

void train_hubo(const TrainConfig& config, uint64_t seed, TrainContext& ctx, const nlohmann::json* resume_from) {
  HuboLearner learner(config.task, config.hubo, config.cmac_q, seed);
  if (resume_from && resume_from->contains("init_coronal")) {
    learner.adopt_coronal(resume_from->at("init_coronal"),
                          cmac_q_config_from_json(resume_from->at("coronal_config"), CmacQConfig{}));
  } else if (resume_from) {
    learner.restore(*resume_from);
  }
  train_then_save(
      [&] {
        while (!learner.converged() && !ctx.should_stop(learner.total_steps(), learner.trials())) {
          const HuboTrialReport r = learner.train_trial();
          EpisodeStats stats;
          stats.episode = r.trial - 1;
          stats.episode_return = r.episode_return;
          stats.steps = r.steps;
          stats.total_steps = learner.total_steps();
          stats.total_episodes = learner.trials();
          stats.reward_window = r.success ? 1.0 : 0.0;
          stats.falls = r.success ? 0 : 1;
          stats.extra = trial_metrics(r, learner);
          ctx.on_episode(stats);
          ctx.save(learner.checkpoint(), learner.policy());
        }
        if (learner.converged()) ctx.stopped_early("converged");
      },
      [&] { ctx.save(learner.checkpoint(), learner.policy()); });
}

nlohmann::json init_hubo_checkpoint(const fs::path& from, const TrainConfig& config) {
  const TrainConfig theirs = train_config_from_json(read_run_config(from));
  if (config.task != "hubo-forward" || theirs.task != "hubo-step" || theirs.learner != "cmac-q") {
    throw ConfigError("--init-from " + from.string() +
                      ": a cmac-q run on hubo-forward starts from a cmac-q run on hubo-step (this run: " + config.task +
                      ", that one: " + theirs.learner + " on " + theirs.task + ")");
  }
  const std::optional<nlohmann::json> state = read_run_checkpoint(from);
  if (!state || !state->contains("coronal"))
    throw ConfigError("--init-from " + excerpt(from.string()) + ": the run has no cmac-q checkpoint");
  return {{"init_coronal", state->at("coronal")}, {"coronal_config", state->at("coronal_config")}};
}

HuboRunSummary finish_hubo_run(const RunDir& run, const TrainConfig& config, uint64_t seed, FILE* progress) {
  HuboRunSummary summary;
  HuboLearner learner(config.task, config.hubo, config.cmac_q, seed);
  const std::optional<nlohmann::json> state = run.read_checkpoint();
  if (!state) throw std::runtime_error("run " + run.path().string() + " has no checkpoint to evaluate");
  learner.restore(*state);
  summary.trials = learner.trials();
  summary.converged = learner.converged();
  summary.converged_at = learner.converged_at();

  // trials.csv from the log: it is the run's record, rolled back with it on a resume.
  std::string csv =
      "trial,success,steps,sway_m,final_velocity_mps,max_roll_deg,max_pitch_deg,epsilon_coronal,epsilon_sagittal,"
      "explored\n";
  for (const nlohmann::json& line : run.read_log()) {
    const int trial = line.value("episode", 0) + 1;
    csv += std::to_string(trial) + ',' + (line.value("hubo/success", false) ? "1" : "0") + ',' +
           std::to_string(line.value(log_key::kEpisodicLength, 0)) + ',' + number(line.value("hubo/sway_m", 0.0)) +
           ',' + number(line.value("hubo/final_velocity_mps", 0.0)) + ',' +
           number(line.value("hubo/max_roll_deg", 0.0)) + ',' + number(line.value("hubo/max_pitch_deg", 0.0)) + ',' +
           number(line.value("charts/epsilon_coronal", 0.0)) + ',' +
           number(line.value("charts/epsilon_sagittal", 0.0)) + ',' + (line.value("hubo/explored", false) ? "1" : "0") +
           '\n';
  }
  const fs::path trials_csv = run.path() / "trials.csv";
  atomic_write(trials_csv, csv);

  for (int k = 1; k <= config.hubo.eval_episodes && !stop_requested().load(); ++k) {
    TrajectoryWriter writer(run.path() / "trajectories" / ("eval-" + std::to_string(k) + ".csv"), learner.walk(),
                            config.task);
    summary.evaluations.push_back(learner.evaluate(writer.observer()));
    writer.finish();
    const HuboTrialReport& e = summary.evaluations.back();
    if (progress) {
      std::fprintf(progress,
                   "hostd: evaluation %d: %s after %d steps, sway %.3f m, final velocity %.2f m/s, max |roll| %.2f "
                   "deg, max |pitch| %.2f deg\n",
                   k, e.success ? "walked" : "failed", e.steps, e.sway_m, e.final_velocity_mps, e.max_roll_deg,
                   e.max_pitch_deg);
    }
  }
  summary.eval_episodes = static_cast<int>(summary.evaluations.size());
  if (summary.eval_episodes > 0) {
    std::string error;
    if (!plot_hubo_figures(trials_csv, run.path() / "trajectories" / "eval-1.csv", run.path() / "figures",
                           run.path().filename().string(), &error)) {
      summary.figures_error = error;
    }
  } else {
    summary.figures_error = stop_requested().load() ? "interrupted before the evaluation episodes"
                                                    : "no evaluation episode (task.eval_episodes 0)";
  }
  return summary;
}

nlohmann::json evaluate_hubo_policy(const nlohmann::json& policy, const TrainConfig& config, int episodes) {
  HuboLearner learner(config.task, config.hubo, config.cmac_q, 1);
  learner.load_policy(policy);
  nlohmann::json j = {{"task", config.task}, {"learner", "cmac-q"}, {"episodes", episodes}};
  int walked = 0;
  for (int k = 0; k < episodes && !stop_requested().load(); ++k) {
    const HuboTrialReport e = learner.evaluate();
    walked += e.success ? 1 : 0;
    j["steps"].push_back(e.steps);
    j["max_abs_roll_deg"].push_back(e.max_roll_deg);
    j["max_abs_pitch_deg"].push_back(e.max_pitch_deg);
    j["sway_m"].push_back(e.sway_m);
    j["final_velocity_mps"].push_back(e.final_velocity_mps);
  }
  j["walked"] = walked;
  return j;
}

nlohmann::json bench_hubo_trials(const std::string& task, double step_length_m, int seeds, int max_trials,
                                 FILE* progress) {
  if (task != "hubo-step" && task != "hubo-forward") {
    throw ConfigError("bench hubo-trials: --task " + task + " is not hubo-step or hubo-forward");
  }
  if (seeds < 1) throw ConfigError("bench hubo-trials: --seeds " + std::to_string(seeds) + " must be >= 1");
  if (max_trials < 1)
    throw ConfigError("bench hubo-trials: --max-trials " + std::to_string(max_trials) + " must be >= 1");
  if (task == "hubo-step" && step_length_m != 0.0) {
    throw ConfigError("bench hubo-trials: --step-length " + number(step_length_m) + " goes with --task hubo-forward");
  }
  if (task == "hubo-forward" && !(step_length_m > 0.0 && step_length_m <= 0.3)) {
    throw ConfigError("bench hubo-trials: --step-length " + number(step_length_m) + " is not in (0, 0.3] m");
  }
  const auto t0 = std::chrono::steady_clock::now();
  HuboTaskConfig in_place;
  HuboTaskConfig walk = in_place;
  walk.step_length_m = task == "hubo-forward" ? step_length_m : 0.0;
  const CmacQConfig step_config = cmac_q_preset("seed000", "hubo-step", 0.0);
  const CmacQConfig agent_config = cmac_q_preset("seed000", task, walk.step_length_m);
  std::vector<int> trials, steps;
  std::vector<double> sway, velocity, roll, pitch, placement, placement_mean, slip;
  int converged = 0, walked_all = 0;
  for (int s = 1; s <= seeds; ++s) {
    HuboLearner learner(task, walk, agent_config, static_cast<uint64_t>(s));
    if (task == "hubo-forward") {
      HuboLearner coronal("hubo-step", in_place, step_config, static_cast<uint64_t>(s));
      while (!coronal.converged() && coronal.trials() < max_trials) coronal.train_trial();
      const nlohmann::json c = coronal.checkpoint();
      learner.adopt_coronal(c.at("coronal"), step_config);
    }
    while (!learner.converged() && learner.trials() < max_trials) learner.train_trial();
    converged += learner.converged() ? 1 : 0;
    trials.push_back(learner.converged() ? learner.converged_at() : max_trials);
    const HuboTrialReport e = learner.evaluate();
    walked_all += e.success ? 1 : 0;
    steps.push_back(e.steps);
    sway.push_back(e.sway_m);
    velocity.push_back(e.final_velocity_mps);
    roll.push_back(e.max_roll_deg);
    pitch.push_back(e.max_pitch_deg);
    placement.push_back(e.worst_placement_m);
    placement_mean.push_back(e.mean_placement_m);
    slip.push_back(e.worst_support_slip_m);
    if (progress != nullptr) {
      std::fprintf(
          progress,
          "hostd bench hubo-trials: seed %d: %s at trial %d; greedy: %d steps, sway %.3f m, final velocity %.2f m/s, "
          "max |roll| %.2f deg, max |pitch| %.2f deg, foot within %.1f mm (mean %.1f), support slip %.1f mm\n",
          s, learner.converged() ? "converged" : "not converged", trials.back(), e.steps, e.sway_m,
          e.final_velocity_mps, e.max_roll_deg, e.max_pitch_deg, 1000 * e.worst_placement_m, 1000 * e.mean_placement_m,
          1000 * e.worst_support_slip_m);
    }
  }
  return {{"bench", "hubo-trials"},
          {"task", task},
          {"step_length_m", walk.step_length_m},
          {"seeds", seeds},
          {"max_trials", max_trials},
          {"converged", converged},
          {"trials_to_converge", trials},
          {"trials_median", median_of(trials)},
          {"trials_worst", *std::max_element(trials.begin(), trials.end())},
          {"converged_sway", sway},
          {"converged_final_velocity", velocity},
          {"max_abs_roll_deg_after", roll},
          {"max_abs_pitch_deg_after", pitch},
          {"placement_error_m", placement},
          {"placement_error_mean_m", placement_mean},
          {"support_slip_m", slip},
          {"greedy_steps", steps},
          {"greedy_walked_all", walked_all},
          {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
}

}  // namespace gaitlab::host
