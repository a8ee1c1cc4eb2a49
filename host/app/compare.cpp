#include "host/app/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>

#include "host/app/commands.hpp"
#include "host/app/backend.hpp"
#include "host/app/compare_plot.hpp"
#include "host/app/tasks.hpp"
#include "host/app/train_config.hpp"
#include "host/config/config_error.hpp"
#include "host/learn/rng.hpp"
#include "host/learn/walker_baselines.hpp"
#include "host/run/run_context.hpp"
#include "host/run/log_keys.hpp"
#include "host/run/run_dir.hpp"

namespace gaitlab::host {

namespace fs = std::filesystem;

RunOutcome outcome_from_log(const std::vector<nlohmann::json>& log, double threshold) {
  RunOutcome o;
  for (const nlohmann::json& line : log) {
    o.episodes += line.value("rollouts", int64_t{1});
    o.falls += line.value("falls", int64_t{0});
    o.steps = line.value("total_steps", o.steps);
    o.wall_s = line.value("wall_s", o.wall_s);
    if (!o.reached && logged_return(line, -1e300) >= threshold) {
      o.reached = true;
      o.episodes_to_threshold = o.episodes;
      o.wall_s_to_threshold = o.wall_s;
    }
  }
  return o;
}

namespace {

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;
};

MeanStd mean_std(const std::vector<double>& xs) {
  MeanStd m;
  if (xs.empty()) return m;
  for (double x : xs) m.mean += x;
  m.mean /= static_cast<double>(xs.size());
  for (double x : xs) m.std += (x - m.mean) * (x - m.mean);
  m.std = std::sqrt(m.std / static_cast<double>(xs.size()));
  return m;
}

}  // namespace

std::string fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

std::string compare_markdown(const std::string& task, const std::vector<std::string>& learners,
                             const std::vector<RunOutcome>& runs, int64_t budget_steps, double threshold,
                             int eval_episodes) {
  std::ostringstream md;
  const std::string t = fixed(threshold, 0);
  md << "# hostd compare: " << task << "\n\n"
     << "Budget " << budget_steps << " env steps per run (a population learner finishes the generation it is in). "
     << "Final evaluation: the run's policy.json on " << eval_episodes
     << " held-out episodes, the same terrains for every run. \"Reached\" means some training return in log.jsonl "
     << "was >= " << t << " (ars: its per-iteration evaluation; neat: the generation's best genome; dqn, ddpg: the "
     << "exploring episode). Falls per 100 episodes count every training rollout.\n\n";
  md << "| learner | final eval return (mean ± std over seeds) | reached " << t << " | episodes to " << t
     << " | wall s to " << t << " | falls / 100 episodes | episodes per run | wall s per run |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const std::string& learner : learners) {
    std::vector<double> finals, to_eps, to_wall, eps, walls;
    int64_t falls = 0;
    int64_t episodes = 0;
    int seeds = 0;
    for (const RunOutcome& r : runs) {
      if (r.learner != learner) continue;
      ++seeds;
      finals.push_back(r.eval.mean_return);
      eps.push_back(static_cast<double>(r.episodes));
      walls.push_back(r.wall_s);
      falls += r.falls;
      episodes += r.episodes;
      if (r.reached) {
        to_eps.push_back(static_cast<double>(r.episodes_to_threshold));
        to_wall.push_back(r.wall_s_to_threshold);
      }
    }
    const MeanStd f = mean_std(finals);
    md << "| " << learner << " | " << fixed(f.mean, 1) << " ± " << fixed(f.std, 1) << " | " << to_eps.size() << "/"
       << seeds << " | " << (to_eps.empty() ? "—" : fixed(mean_std(to_eps).mean, 0)) << " | "
       << (to_wall.empty() ? "—" : fixed(mean_std(to_wall).mean, 1)) << " | "
       << (episodes > 0 ? fixed(100.0 * static_cast<double>(falls) / static_cast<double>(episodes), 1) : "—")
       << " | " << fixed(mean_std(eps).mean, 0) << " | " << fixed(mean_std(walls).mean, 1) << " |\n";
  }
  md << "\n## Every run\n\n"
     << "| learner | seed | final eval return | eval falls | episodes | env steps | falls | wall s | first >= " << t
     << " at episode |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const RunOutcome& r : runs) {
    md << "| " << r.learner << " | " << r.seed << " | " << fixed(r.eval.mean_return, 1) << " ± "
       << fixed(r.eval.std_return, 1) << " | " << r.eval.falls << "/" << r.eval.episodes << " | " << r.episodes
       << " | " << r.steps << " | " << r.falls << " | " << fixed(r.wall_s, 1) << " | "
       << (r.reached ? std::to_string(r.episodes_to_threshold) : "—") << " |\n";
  }
  return md.str();
}

int run_compare(const CompareArgs& args) {
  if (resolve_backend({"compare", args.task, "", std::nullopt, false, false}) != Backend::Simulated) {
    throw ConfigError("--task " + args.task + ": compare trains in-process, on a simulated task (walker, walker-ode)");
  }
  if (args.learners.empty()) throw ConfigError("--learners: name at least one learner");
  for (const std::string& l : args.learners) {
    if (std::find(kLearners.begin(), kLearners.end(), l) == kLearners.end()) {
      throw ConfigError("--learners: \"" + l + "\" is not a learner (known: " + joined(kLearners) + ")");
    }
    // The HUBO tasks' learner is measured by trials to convergence: `hostd bench hubo-trials`.
    if (l == "cmac-q") throw ConfigError("--learners: cmac-q learns the HUBO tasks, not " + args.task);
  }
  if (args.seeds < 1) throw ConfigError("--seeds " + std::to_string(args.seeds) + " is not >= 1");
  if (args.budget_steps < 1) throw ConfigError("--budget-steps " + std::to_string(args.budget_steps) + " is not >= 1");
  if (args.eval_episodes < 1) {
    throw ConfigError("--eval-episodes " + std::to_string(args.eval_episodes) + " is not >= 1");
  }

  const double threshold =
      args.threshold ? *args.threshold : simulated_task_factory(args.task, "ars")(1)->spec().solved_return;
  if (std::error_code ec; fs::exists(args.runs_root, ec) && !fs::is_directory(args.runs_root, ec)) {
    throw ConfigError("--run-dir " + excerpt(args.runs_root.string()) + " is not a directory");
  }
  const fs::path dir = args.runs_root / make_run_id(args.task, "compare", static_cast<uint64_t>(args.seeds));
  if (fs::exists(dir)) throw std::runtime_error("compare directory " + dir.string() + " already exists");
  fs::create_directories(dir);
  FILE* progress = args.quiet ? nullptr : stderr;
  if (progress) {
    std::fprintf(progress, "hostd compare: %zu learners x %d seeds, %lld steps each, %d at a time, in %s\n",
                 args.learners.size(), args.seeds, static_cast<long long>(args.budget_steps), args.threads,
                 dir.c_str());
  }
  // Every terrain a final policy is judged on is the same for every run.
  const uint64_t eval_seed = mix_seed(0xC011A7E5ull);
  struct Job {
    std::string learner;
    uint64_t seed;
  };
  std::vector<Job> jobs;
  for (const std::string& l : args.learners) {
    for (int s = 1; s <= args.seeds; ++s) jobs.push_back({l, static_cast<uint64_t>(s)});
  }
  install_stop_handlers();
  std::mutex progress_mutex;
  size_t done = 0;
  WorkerPool pool(args.threads);
  const std::vector<RunOutcome> runs = pool.map(jobs.size(), [&](size_t k) {
    const Job& job = jobs[k];
    const TrainConfig config = load_train_config(std::nullopt, std::nullopt, job.learner, args.task);
    RunDir run = RunDir::create(dir, job.learner + "-seed" + std::to_string(job.seed));
    Budget budget;
    budget.steps = args.budget_steps;
    nlohmann::json saved = to_json(config);
    saved["run"] = {{"seed", job.seed},
                    {"backend", backend_name(Backend::Simulated)},
                    {"threads", 1},
                    {"budget", {{"steps", budget.steps}, {"episodes", 0}, {"generations", 0}, {"minutes", 0}}}};
    run.write_config(saved);
    RunContext ctx(run, budget, nullptr);
    train_simulated(config, job.seed, ctx, 1);
    std::string plot_error;
    plot_curve(run.log_path(), run.curve_path(), run.path().filename().string(), &plot_error);

    std::ifstream policy_file(run.policy_path());
    const nlohmann::json policy = nlohmann::json::parse(policy_file);
    const EnvFactory factory = simulated_task_factory(args.task, job.learner);
    WorkerPool serial(1);
    RunOutcome o = outcome_from_log(run.read_log(), threshold);
    o.learner = job.learner;
    o.seed = job.seed;
    o.eval = evaluate_episodes(factory, actor_from_policy(policy, factory(job.seed)->spec()), args.eval_episodes,
                               eval_seed, serial);
    if (progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      ++done;
      std::fprintf(progress, "hostd compare: [%zu/%zu] %s seed %llu: eval %.1f +- %.1f, %lld episodes, %.1f s\n", done,
                   jobs.size(), job.learner.c_str(), static_cast<unsigned long long>(job.seed), o.eval.mean_return,
                   o.eval.std_return, static_cast<long long>(o.episodes), o.wall_s);
    }
    return o;
  });

  // What the learners must beat: blind and scripted policies on the same held-out episodes.
  const EnvFactory raw = simulated_task_factory(args.task, "baseline");
  const EnvSpec spec = raw(1)->spec();
  const std::vector<std::string>& baseline_names = walker_baseline_names();
  const std::vector<EvalSummary> baselines = pool.map(baseline_names.size(), [&](size_t k) {
    WorkerPool serial(1);
    return evaluate_episodes(raw, walker_baseline(baseline_names[k], spec, eval_seed), args.eval_episodes, eval_seed,
                             serial);
  });
  std::string md = compare_markdown(args.task, args.learners, runs, args.budget_steps, threshold, args.eval_episodes);
  md += "\nThe same " + std::to_string(args.eval_episodes) + " held-out episodes, played by policies that learn nothing:\n\n";
  md += "| baseline | eval return (mean ± std over episodes) | falls |\n|---|---|---|\n";
  nlohmann::json baseline_json = nlohmann::json::array();
  for (size_t k = 0; k < baselines.size(); ++k) {
    md += "| " + baseline_names[k] + " | " + fixed(baselines[k].mean_return, 1) + " ± " + fixed(baselines[k].std_return, 1) +
          " | " + std::to_string(baselines[k].falls) + "/" + std::to_string(baselines[k].episodes) + " |\n";
    baseline_json.push_back({{"baseline", baseline_names[k]}, {"eval", to_json(baselines[k])}});
  }
  atomic_write(dir / "compare.md", md);
  nlohmann::json summary = nlohmann::json::array();
  for (const RunOutcome& r : runs) {
    summary.push_back({{"learner", r.learner},
                       {"seed", r.seed},
                       {"episodes", r.episodes},
                       {"steps", r.steps},
                       {"falls", r.falls},
                       {"wall_s", r.wall_s},
                       {"reached", r.reached},
                       {"episodes_to_threshold", r.episodes_to_threshold},
                       {"wall_s_to_threshold", r.wall_s_to_threshold},
                       {"eval", to_json(r.eval)}});
  }
  atomic_write(dir / "compare.json", nlohmann::json({{"task", args.task},
                                                     {"threshold", threshold},
                                                     {"budget_steps", args.budget_steps},
                                                     {"eval_episodes", args.eval_episodes},
                                                     {"runs", summary},
                                                     {"baselines", baseline_json}})
                                         .dump(2) +
                                         "\n");
  std::string plot_error;
  const bool plotted = plot_compare(dir, args.learners, runs, args.task, threshold, &plot_error);
  if (!plotted) std::fprintf(stderr, "hostd compare: no compare.png: %s\n", plot_error.c_str());
  std::printf("%s\n", md.c_str());
  if (stop_requested().load()) std::printf("interrupted: the runs stopped early; the table covers what they did\n");
  std::printf("compare: %s\n", (dir / "compare.md").c_str());
  if (plotted) std::printf("plot: %s\n", (dir / "compare.png").c_str());
  return kExitOk;
}

}  // namespace gaitlab::host
