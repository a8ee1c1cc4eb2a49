#include "host/app/commands.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "host/app/brat_backends.hpp"
#include "host/app/emulator_support.hpp"
#include "host/app/hubo_runs.hpp"
#include "host/app/tasks.hpp"
#include "host/app/train_config.hpp"
#include "host/env/mega_balance.hpp"
#include "host/learn/baselines.hpp"
#include "host/learn/walker_baselines.hpp"
#include "host/learn/bench.hpp"
#include "host/config/config_error.hpp"
#include "host/config/json_file.hpp"
#include "host/learn/dqn.hpp"
#include "host/learn/evaluate.hpp"
#include "host/run/log_keys.hpp"
#include "host/run/run_dir.hpp"

namespace gaitlab::host {

namespace fs = std::filesystem;

namespace {

// Checked (and the secret file read) before anything is created, such as a run directory.
void check_link_flags(const ConnectOptions& c) {
  SessionOptions scratch;
  apply_link_flags(c.port, c.secret_file, c.take_over, scratch);
}

nlohmann::json capabilities_json(const proto::Capabilities& c) {
  nlohmann::json joints = nlohmann::json::array();
  for (uint8_t i = 0; i < c.joint_count; ++i) {
    joints.push_back({{"kind", c.joints[i].kind == proto::JointKind::StepperSteps ? "stepper_steps" : "servo_us"},
                      {"min", c.joints[i].min},
                      {"max", c.joints[i].max}});
  }
  char schema[16];
  std::snprintf(schema, sizeof schema, "0x%08x", static_cast<unsigned>(c.schema_hash));
  const char* sensor = c.sensor == proto::SensorKind::Adxl345   ? "adxl345"
                       : c.sensor == proto::SensorKind::Mpu6050 ? "mpu6050"
                                                                : "none";
  return {{"robot", proto::robot_kind_name(c.robot)},
          {"firmware_version", std::to_string(c.fw_major) + "." + std::to_string(c.fw_minor) + "." +
                                   std::to_string(c.fw_patch)},
          {"protocol_version", c.protocol_version},
          {"schema_hash", schema},
          {"reset_cause", c.reset_cause},
          {"sensor", sensor},
          {"accel_lsb_per_g", c.accel_lsb_per_g},
          {"heartbeat_timeout_ms", c.heartbeat_timeout_ms},
          {"joint_count", c.joint_count},
          {"joints", joints}};
}

nlohmann::json sample_json(const RobotSample& s) {
  return {{"counter", s.counter},
          {"device_time_s", s.device_time_s},
          {"accel_g", s.accel_g},
          {"positions", s.positions},
          {"flags", s.flags}};
}

}  // namespace

Budget default_budget(const std::string& learner) {
  Budget b;
  if (learner == "dqn") b.steps = 3000;
  if (learner == "neat" || learner == "ars") b.generations = 20;
  if (learner == "ddpg") b.steps = 50000;
  if (learner == "cmac-q") b.episodes = 100;  // trials; a run that converges stops earlier
  return b;
}

namespace {

std::string default_task(const std::string& robot) { return robot == "brat" ? "brat-walk" : "mega-balance"; }

// Which robot, task, learner and backend go together; the message names the one that does not fit.
void check_task_fits(const TrainConfig& c) {
  if (c.task == "mega-balance" && c.robot != "mega") {
    throw ConfigError("--task mega-balance is the Mega biped's; --robot " + c.robot + " runs brat-walk");
  }
  if (c.task == "brat-walk" && c.robot != "brat") {
    throw ConfigError("--task brat-walk is the BRAT's; add --robot brat (not --robot " + c.robot + ")");
  }
  if (c.task == "mega-balance" && c.learner != "dqn") {
    throw ConfigError("--learner " + c.learner + " on --task mega-balance: only dqn so far (" + c.learner +
                      " runs on --task walker)");
  }
  if (is_hubo_task(c.task) != (c.learner == "cmac-q")) {
    throw ConfigError(c.learner == "cmac-q" ? "--learner cmac-q trains the HUBO tasks (--task hubo-step or hubo-forward), not --task " + c.task
                                            : "--task " + c.task + " is learned by cmac-q (seed 000's CMAC Q-learning), not --learner " + c.learner);
  }
  if (c.task == "brat-walk" && c.learner == "dqn") {
    throw ConfigError("--learner dqn on --task brat-walk: the BRAT's actions are continuous joint angles; use neat, "
                      "ars or ddpg");
  }
}

// --init-from: the population of a finished NEAT run (the simulated one, usually) starts this run.
nlohmann::json init_checkpoint(const std::filesystem::path& from, const TrainConfig& config) {
  if (config.learner == "cmac-q") return init_hubo_checkpoint(from, config);
  const TrainConfig theirs = train_config_from_json(read_run_config(from));
  if (config.learner != "neat" || theirs.learner != "neat") {
    throw ConfigError("--init-from " + from.string() + ": seeds a neat run from a neat run (this run: " +
                      config.learner + ", that one: " + theirs.learner + ")");
  }
  if (theirs.task != config.task) {
    throw ConfigError("--init-from " + from.string() + ": that run trained " + theirs.task + ", this one " +
                      config.task);
  }
  std::optional<nlohmann::json> state = read_run_checkpoint(from);
  if (!state) throw ConfigError("--init-from " + excerpt(from.string()) + ": the run has no checkpoint");
  // The population, species and innovations carry over; the counters of the old run do not.
  (*state)["loop"] = {{"total_steps", 0}, {"episodes", 0}};
  return *state;
}

Backend resolve_train_backend(const TrainConfig& config, const TrainArgs& args) {
  return resolve_backend({"train", config.task, config.robot, args.connect.port, args.connect.in_process, args.emulate,
                          args.connect.pushes});
}

int64_t checkpoint_generation(const nlohmann::json& state) {
  return state.at("neat").value("generation", int64_t{0});
}

// --resume continues the run as it was configured: a flag that would configure it otherwise is
// refused, naming both, rather than silently ignored. Budgets and --threads are the resume's own.
void check_resume_flags(const TrainArgs& args, const TrainConfig& run, uint64_t run_seed) {
  const std::string prefix = "--resume " + excerpt(args.resume->string()) + ": ";
  const std::string keep = " (a resumed run keeps its config.json; start a new run to change it)";
  if (args.init_from) throw ConfigError(prefix + "--init-from starts a new run; it cannot go with --resume");
  auto differs = [&](const char* flag, const std::optional<std::string>& given, const std::string& theirs) {
    if (given && *given != theirs) {
      throw ConfigError(prefix + flag + " " + excerpt(*given) + " disagrees with the run's " + excerpt(theirs) + keep);
    }
  };
  differs("--robot", args.robot, run.robot);
  differs("--task", args.task, run.task);
  differs("--learner", args.learner, run.learner);
  differs("--preset", args.preset, run.preset);
  if (args.seed) differs("--seed", std::to_string(*args.seed), std::to_string(run_seed));
  if (!args.config_file) return;
  TrainConfig given = load_train_config(args.config_file, args.preset, run.learner, run.task);
  given.robot = run.robot;  // the robot comes from --robot, checked above
  const nlohmann::json ours = to_json(run);
  const nlohmann::json theirs = to_json(given);
  const nlohmann::json patch = nlohmann::json::diff(ours, theirs);
  if (patch.empty()) return;
  const nlohmann::json::json_pointer at(patch[0].at("path").get<std::string>());
  std::string key = at.to_string().substr(1);
  std::replace(key.begin(), key.end(), '/', '.');
  auto value = [&](const nlohmann::json& j) { return j.contains(at) ? excerpt(j.at(at).dump()) : "nothing"; };
  throw ConfigError(prefix + "--config " + excerpt(args.config_file->string()) + " sets " + key + " to " +
                    value(theirs) + ", the run has " + value(ours) + keep);
}

// What a HUBO run adds to train's summary (docs/hubo-runs.md).
void print_hubo_summary(const HuboRunSummary& s, const RunDir& run) {
  std::printf("converged: %s\n", s.converged ? ("at trial " + std::to_string(s.converged_at)).c_str() : "no");
  for (size_t k = 0; k < s.evaluations.size(); ++k) {
    const HuboTrialReport& e = s.evaluations[k];
    std::printf("eval_%zu: %s, %d steps, sway %.3f m, final velocity %.2f m/s, max |roll| %.2f deg, max |pitch| %.2f deg\n",
                k + 1, e.success ? "walked" : "failed", e.steps, e.sway_m, e.final_velocity_mps, e.max_roll_deg, e.max_pitch_deg);
  }
  if (s.eval_episodes > 0) std::printf("trajectories: %s\n", (run.path() / "trajectories").c_str());
  if (s.figures_error.empty()) {
    std::printf("figures: %s\n", (run.path() / "figures").c_str());
  } else {
    std::fprintf(stderr, "hostd: no figures: %s\n", s.figures_error.c_str());
  }
}

// The run's robot and learner loop, from connecting to the final checkpoint.
void train_in(RunDir& run, const TrainConfig& config, const TrainArgs& args, Backend backend,
              const ConnectOptions& connect, RunContext& ctx, const nlohmann::json* resume_from, FILE* progress) {
  const int threads = std::max(1, args.threads);
  if (backend == Backend::Simulated) {
    if (progress) {
      std::fprintf(progress, "hostd: training %s on the %s (in-process, %d threads), run %s\n",
                   config.learner.c_str(), config.task.c_str(), threads, run.path().c_str());
    }
    train_simulated(config, connect.seed, ctx, threads, resume_from);
    return;
  }
  Connection conn = connect_for_run(backend, connect);
  if (progress) {
    const std::string where = conn.backend == Backend::EmulatorPty ? "gaitlab-emu over " + conn.robot->describe()
                                                                     : conn.robot->describe();
    std::fprintf(progress, "hostd: training %s on %s, run %s\n", config.learner.c_str(), where.c_str(),
                 run.path().c_str());
  }
  if (config.task == "brat-walk") {
    BratWalkBackends walk(conn, args.ask_distance);
    const EnvFactory factory = walk.factory(*conn.robot, config.brat_walk);
    // One robot: genomes and directions take turns on it.
    if (config.learner == "neat") train_neat(factory, config.neat, connect.seed, ctx, 1, resume_from);
    if (config.learner == "ars") train_ars(factory, config.ars, connect.seed, ctx, 1, resume_from);
    if (config.learner == "ddpg") train_ddpg(*factory(connect.seed), config.ddpg, connect.seed, ctx, resume_from);
  } else {
    MegaBalanceTask task(*conn.robot, config.mega_balance);
    train_dqn(task, config.dqn, connect.seed, ctx, resume_from);
  }
  conn.robot->stop();
}

}  // namespace

int run_train(const TrainArgs& args) {
  // First of all: from here on Ctrl-C is noticed (and a run directory cleaned up), never fatal.
  install_stop_handlers();
  check_link_flags(args.connect);
  if (args.connect.port) check_port_argument(*args.connect.port, args.connect.baud);
  TrainConfig config;
  uint64_t seed = args.seed.value_or(1);
  std::optional<RunDir> run;
  std::optional<nlohmann::json> checkpoint;
  Backend backend = Backend::Simulated;
  bool pushes = args.connect.pushes;
  if (args.resume) {
    try {
      run.emplace(RunDir::open(*args.resume));
    } catch (const ConfigError& e) {
      throw ConfigError(std::string("--resume: ") + e.what());
    }
    const nlohmann::json saved = run->read_config();
    config = train_config_from_json(saved);
    seed = saved.contains("run") ? saved["run"].value("seed", seed) : seed;
    check_resume_flags(args, config, seed);
    // The world is the run's: a resumed run keeps (or keeps not having) its pushes.
    pushes = saved.contains("run") && saved["run"].value("pushes", false);
    if (args.connect.pushes && !pushes) {
      throw ConfigError("--resume " + excerpt(args.resume->string()) + ": --pushes, but the run trained without them");
    }
    checkpoint = run->read_checkpoint();
    if (!checkpoint) {
      throw ConfigError("--resume " + excerpt(args.resume->string()) + ": the run has no checkpoint to resume from (" +
                        run->checkpoint_path().string() + ")");
    }
    backend = resolve_train_backend(config, args);
    // The log continues from the checkpoint: lines of episodes after it (a crash) are dropped, so the
    // summary, the curve and the reward windows count each episode once. An older checkpoint without
    // the count keeps every whole line.
    const auto lines = checkpoint->find("log_lines");
    run->rollback_log(lines != checkpoint->end() && lines->is_number_integer() ? std::optional(lines->get<int64_t>())
                                                                                : std::nullopt);
  } else {
    const std::string robot = args.robot.value_or("mega");
    const std::string task = args.task ? *args.task : default_task(robot);
    const std::string learner = args.learner.value_or(is_hubo_task(task) ? "cmac-q" : "dqn");
    config = load_train_config(args.config_file, args.preset, learner, task);
    config.robot = robot;
    check_task_fits(config);
    backend = resolve_train_backend(config, args);
    if (args.init_from) checkpoint = init_checkpoint(*args.init_from, config);
    if (config.task == "hubo-forward" && !args.init_from) {
      // Both agents then start from nothing, and a fall in the first steps is the sagittal
      // agent's to answer for: the sway never learns (60 trials without a success on seed 1).
      std::fprintf(stderr,
                   "hostd: warning: hubo-forward without --init-from starts the coronal agent untrained too; seed 000 "
                   "trains it first (hostd train --task hubo-step --learner cmac-q, then --init-from that run)\n");
    }
    run.emplace(RunDir::create(args.runs_root, make_run_id(config.task, config.learner, seed)));
  }

  ConnectOptions connect = args.connect;
  connect.robot = config.robot;
  connect.seed = seed;
  connect.pushes = pushes;
  connect.emulator_events = run->path() / "emulator.jsonl";

  Budget budget = args.budget.steps || args.budget.episodes || args.budget.generations || args.budget.minutes
                      ? args.budget
                      : default_budget(config.learner);
  // A run seeded from another counts its generations from where that one stopped.
  if (args.init_from && budget.generations > 0) budget.generations += checkpoint_generation(*checkpoint);
  FILE* progress = args.quiet ? nullptr : stderr;
  RunContext ctx(*run, budget, progress);
  try {
    if (!args.resume) {
      nlohmann::json saved = to_json(config);
      saved["run"] = {{"seed", seed},
                      {"port", connect.port ? *connect.port : ""},
                      {"backend", backend_name(backend)},
                      {"pushes", connect.pushes},
                      {"threads", args.threads},
                      {"budget",
                       {{"steps", budget.steps},
                        {"episodes", budget.episodes},
                        {"generations", budget.generations},
                        {"minutes", budget.minutes}}}};
      run->write_config(saved);
    }
    train_in(*run, config, args, backend, connect, ctx, checkpoint ? &*checkpoint : nullptr, progress);
  } catch (...) {
    // A new run that failed before its first episode (the robot never answered, Ctrl-C while
    // connecting) holds nothing worth keeping; after it, the learner has saved its checkpoint.
    if (!args.resume && run->log_lines() == 0) run->discard();
    throw;
  }
  if (progress && ::isatty(::fileno(progress))) std::fputc('\n', progress);

  std::string plot_error;
  const bool plotted = plot_curve(run->log_path(), run->curve_path(),
                                  run->path().filename().string(), &plot_error);
  if (!plotted) std::fprintf(stderr, "hostd: no curve: %s\n", plot_error.c_str());

  const auto log = run->read_log();
  std::printf("run: %s\n", run->path().c_str());
  std::printf("stopped: %s\n", ctx.stop_reason());
  std::printf("episodes: %zu\n", log.size());
  if (!log.empty()) {
    std::printf("total_steps: %lld\n", static_cast<long long>(log.back().value("total_steps", 0LL)));
    std::printf("reward_window_first: %.4f\n", log.front().value("reward_window", 0.0));
    std::printf("reward_window_last: %.4f\n", log.back().value("reward_window", 0.0));
    std::printf("return_first: %.4f\n", logged_return(log.front(), 0.0));
    std::printf("return_last: %.4f\n", logged_return(log.back(), 0.0));
  }
  std::printf("policy: %s\n", run->policy_path().c_str());
  if (plotted) std::printf("curve: %s\n", run->curve_path().c_str());
  if (config.learner == "cmac-q") print_hubo_summary(finish_hubo_run(*run, config, seed, progress), *run);
  return kExitOk;
}

int run_eval(const EvalArgs& args) {
  check_link_flags(args.connect);
  if (args.policy.empty() && !args.baseline) throw ConfigError("eval: give --policy FILE or --baseline NAME");
  nlohmann::json policy;
  std::string learner = "baseline";
  if (!args.baseline) {
    policy = read_json_file(args.policy, "policy");
    learner = policy.is_object() ? policy.value("learner", "") : "";
    if (std::find(kLearners.begin(), kLearners.end(), learner) == kLearners.end()) {
      throw ConfigError("policy " + args.policy.string() + ": \"learner\" " + nlohmann::json(learner).dump() +
                        " is not a known learner (known: " + joined(kLearners) + ")");
    }
  }
  // The task is the run's own unless --task says otherwise.
  const fs::path sibling = args.policy.parent_path() / "config.json";
  std::optional<TrainConfig> run_config;
  if (!args.baseline && fs::exists(sibling)) run_config = train_config_from_json(read_json_file(sibling, "config"));
  const std::string task = args.task ? *args.task : run_config ? run_config->task : "mega-balance";
  if (args.baseline && task != "mega-balance" && !is_walker_task(task)) {
    throw ConfigError("--baseline " + *args.baseline + ": baselines drive the Mega (--task mega-balance) or a walker (" +
                      "walker, walker-ode), not " + task);
  }
  const std::string robot = task == "brat-walk" ? "brat" : "mega";
  const Backend backend =
      resolve_backend({"eval", task, robot, args.connect.port, args.connect.in_process, args.emulate, args.connect.pushes});

  if (backend == Backend::Simulated && learner == "cmac-q") {
    if (!run_config) throw ConfigError("eval: a cmac-q policy is evaluated beside its run's config.json (" + sibling.string() + ")");
    if (args.task && *args.task != run_config->task) {
      throw ConfigError("eval: --task " + *args.task + ", but the policy learned " + run_config->task);
    }
    std::printf("%s\n", evaluate_hubo_policy(policy, *run_config, args.episodes).dump().c_str());
    return kExitOk;
  }
  if (backend == Backend::Simulated) {
    const EnvFactory factory = simulated_task_factory(task, learner);
    const EnvSpec spec = factory(args.seed)->spec();
    const ActorFactory actor =
        args.baseline ? walker_baseline(*args.baseline, spec, args.seed) : actor_from_policy(policy, spec);
    WorkerPool pool(args.threads);
    nlohmann::json result = to_json(evaluate_episodes(factory, actor, args.episodes, args.seed, pool));
    result["task"] = task;
    result["learner"] = learner;
    if (args.baseline) result["baseline"] = *args.baseline;
    std::printf("%s\n", result.dump().c_str());
    return kExitOk;
  }

  // The task's settings: --config, else the run's own, else the defaults.
  TrainConfig task_config;
  task_config.task = task;
  if (args.config_file) {
    // A baseline reads only the task's settings; dqn is the learner the Mega's task is trained with.
    task_config = load_train_config(args.config_file, std::nullopt, args.baseline ? "dqn" : learner, task);
  } else if (run_config) {
    task_config = *run_config;
  }
  ConnectOptions connect = args.connect;
  connect.seed = args.seed;
  connect.robot = robot;
  install_stop_handlers();
  Connection conn = connect_for_run(backend, connect);
  std::optional<BratWalkBackends> walk;
  std::unique_ptr<Env> task_env;
  BratWalkTask* brat = nullptr;
  if (task == "brat-walk") {
    walk.emplace(conn, false, args.truth_file);
    task_env = walk->factory(*conn.robot, task_config.brat_walk)(args.seed);
    brat = static_cast<BratWalkTask*>(task_env.get());
  } else {
    task_env = std::make_unique<MegaBalanceTask>(*conn.robot, task_config.mega_balance);
  }
  Env& env = *task_env;
  Actor act = args.baseline ? mega_baseline(*args.baseline, env.spec(), args.seed)()
                            : actor_from_policy(policy, env.spec())();

  double total_return = 0.0;
  double total_reward = 0.0;
  int64_t steps = 0;
  int64_t falls = 0;
  int episodes = 0;
  nlohmann::json distances = nlohmann::json::array();
  // In-process, the Mega's ground truth tells a policy that keeps the body level from one whose
  // accelerometer "falls" are the legs' jerks.
  EmulatorAccess* const mega_truth = brat ? nullptr : conn.in_process;
  const double threshold_deg = task_config.mega_balance.tilt_threshold_deg;
  int64_t truth_over = 0;
  double truth_tilt_sum = 0.0;
  for (; episodes < args.episodes && !stop_requested().load(); ++episodes) {
    std::vector<float> obs = env.reset();
    double ret = 0.0;
    for (;;) {
      const StepResult r = act(env, obs);
      ret += r.reward;
      total_reward += r.reward;
      ++steps;
      falls += r.fell ? 1 : 0;
      if (mega_truth) {
        const double tilt = mega_truth_tilt_deg(*mega_truth);
        truth_tilt_sum += tilt;
        truth_over += tilt > threshold_deg ? 1 : 0;
      }
      obs = r.obs;
      if (r.terminated || r.truncated || stop_requested().load()) break;
    }
    total_return += ret;
    if (brat) distances.push_back(brat->episode_distance());
  }
  conn.robot->stop();
  nlohmann::json result = {{"episodes", episodes},
                                 {"steps", steps},
                                 {"mean_return", episodes ? total_return / episodes : 0.0},
                                 {"mean_reward", steps ? total_reward / static_cast<double>(steps) : 0.0},
                                 {"falls", falls},
                                 {"task", task},
                                 {"learner", learner},
                                 {"robot", conn.robot->describe()}};
  if (args.baseline) result["baseline"] = *args.baseline;
  if (brat) result["distance_m"] = distances;
  if (mega_truth && steps > 0) {
    result["truth"] = {{"tilt_over_threshold_steps", truth_over},
                       {"mean_tilt_deg", truth_tilt_sum / static_cast<double>(steps)}};
  }
  std::printf("%s\n", result.dump().c_str());
  return kExitOk;
}

int run_probe(const ProbeArgs& args) {
  SessionOptions options;
  // The whole probe fits in the timeout: half waiting for the first heartbeat (the board may be
  // resetting), the rest for three HELLOs.
  options.first_heartbeat_wait = std::chrono::milliseconds(args.timeout_ms / 2);
  options.hello_attempts = 3;
  options.hello_timeout = std::chrono::milliseconds(std::max(1, args.timeout_ms / 6));
  options.reconnect = false;
  // A probe asks once and says what it got; ten re-sent copies would take it past its timeout.
  options.retransmits = 2;
  check_port_argument(args.port, args.baud);
  apply_link_flags(args.port, args.secret_file, args.take_over, options);
  std::unique_ptr<Session> session;
  try {
    session = Session::open_port(args.port, args.baud, options);
  } catch (const LinkError& e) {
    std::fprintf(stderr, "hostd probe: %s\n", e.what());
    return kExitFailure;
  }
  proto::JointCommand nothing{};
  nothing.mode = proto::CommandMode::RelativeSteps;
  nothing.count = session->capabilities().joint_count;
  const RobotSample sample = session->command(nothing);
  const auto caps = capabilities_json(session->capabilities());
  if (args.json) {
    std::printf("%s\n", nlohmann::json({{"port", args.port}, {"capabilities", caps}, {"sample", sample_json(sample)}})
                            .dump()
                            .c_str());
    return kExitOk;
  }
  std::printf("port: %s\n", session->describe().c_str());
  std::printf("robot: %s\n", caps["robot"].get<std::string>().c_str());
  std::printf("firmware: %s\n", caps["firmware_version"].get<std::string>().c_str());
  std::printf("protocol: v%d schema %s\n", caps["protocol_version"].get<int>(),
              caps["schema_hash"].get<std::string>().c_str());
  std::printf("reset cause: 0x%02x\n", caps["reset_cause"].get<int>());
  std::printf("sensor: %s (%d LSB/g)\n", caps["sensor"].get<std::string>().c_str(),
              caps["accel_lsb_per_g"].get<int>());
  std::printf("heartbeat timeout: %d ms\n", caps["heartbeat_timeout_ms"].get<int>());
  std::printf("joints: %d\n", caps["joint_count"].get<int>());
  for (const auto& j : caps["joints"]) {
    std::printf("  %s %d..%d\n", j["kind"].get<std::string>().c_str(), j["min"].get<int>(), j["max"].get<int>());
  }
  std::printf("sample: accel_g %.3f %.3f %.3f  positions", sample.accel_g[0], sample.accel_g[1], sample.accel_g[2]);
  for (auto p : sample.positions) std::printf(" %d", p);
  std::printf("\n");
  return kExitOk;
}

int run_bench(const BenchArgs& args) {
  nlohmann::json result;
  if (args.name == "dqn-update") {
    result = bench_dqn_update(args.seconds);
  } else if (args.name == "walker-steps") {
    // Read the peer's figure first: a bad file is refused before three seconds of measuring.
    nlohmann::json peer;
    if (args.peer_file) {
      peer = read_json_file(*args.peer_file, "peer");
      const auto it = peer.is_object() ? peer.find("steps_per_s") : peer.end();
      if (it == peer.end() || !it->is_number() || it->get<double>() <= 0.0) {
        throw ConfigError("--peer " + args.peer_file->string() + ": \"steps_per_s\" " +
                          (it == peer.end() ? std::string("is missing") : it->dump() + " is not a number > 0") +
                          " (tools/bench-gymnasium-walker writes it)");
      }
    }
    result = bench_simulated_steps(args.seconds);
    if (args.peer_file) {
      result["peer"] = peer;
      const double peer_steps = peer.at("steps_per_s").get<double>();
      result["ratio_to_peer"] = result.at("steps_per_s_single").get<double>() / peer_steps;
      result["lockstep_ratio_to_peer"] = result.at("lockstep_steps_per_s_single").get<double>() / peer_steps;
    }
  } else if (args.name == "humanoid-steps") {
    require_emulator("bench \"humanoid-steps\"");
    result = bench_humanoid_steps(args.seconds, args.urdf);
  } else if (args.name == "hubo-trials") {
    require_emulator("bench \"hubo-trials\"");
    const double step = args.step_length.value_or(args.task == "hubo-forward" ? 0.15 : 0.0);
    result = bench_hubo_trials(args.task, step, args.seeds, args.max_trials, args.quiet ? nullptr : stderr);
  } else if (args.name == "neat-xor") {
    result = bench_neat_xor(args.seeds, std::max(1, args.threads));
  } else if (args.name == "ars-walker") {
    require_emulator("bench \"ars-walker\"");
    ArsBenchOptions opts;
    opts.minutes = args.minutes;
    opts.threads = std::max(1, args.threads);
    opts.seed = args.seed;
    opts.progress = args.quiet ? nullptr : stderr;
    const ArsConfig config = load_train_config(args.config_file, std::nullopt, "ars", "walker").ars;
    result = bench_ars(simulated_task_factory("walker", "ars"), config, opts);
  } else {
    throw ConfigError("bench: unknown benchmark '" + args.name + "' (known: " + joined(kBenchmarks) + ")");
  }
  std::printf("%s\n", result.dump().c_str());
  return kExitOk;
}

}  // namespace gaitlab::host
