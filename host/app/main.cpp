// hostd: trains learners on a robot over a serial port, or on its emulator.
//   hostd train   --robot mega --learner dqn [--port PATH | --emulate [--in-process]] ...
//   hostd eval    --policy FILE [--port PATH | --emulate]
//   hostd probe   --port PATH [--json]
//   hostd bench   dqn-update | walker-steps | neat-xor | ars-walker | humanoid-steps | hubo-trials
//   hostd compare --task walker --learners dqn,neat,ddpg,ars --seeds 5 --budget-steps N
// Exit codes: 0 done (Ctrl-C included: the run is checkpointed), 1 the robot, the link or a write
// failed, 2 the command line or a configuration is wrong, 130 Ctrl-C while connecting.
#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>

#include "host/app/commands.hpp"
#include "host/app/train_config.hpp"
#include "host/config/config_error.hpp"
#include "host/learn/baselines.hpp"
#include "host/learn/walker_baselines.hpp"
#include "host/link/robot.hpp"
#include "host/run/run_context.hpp"

namespace {

using gaitlab::host::excerpt;

// A count (a budget of steps, episodes, generations): a whole number from `min`, checked on the text
// so that -1 or 2^66 is refused with its value instead of meaning "for ever" or being clamped.
CLI::Validator whole_number(int64_t min) {
  return CLI::Validator(
      [min](std::string& text) -> std::string {
        int64_t v = 0;
        const char* end = text.data() + text.size();
        const auto [at, ec] = std::from_chars(text.data(), end, v);
        if (ec == std::errc::result_out_of_range) return excerpt(text) + " is too large (at most 2^63 - 1)";
        if (ec != std::errc() || at != end) return excerpt(text) + " is not a whole number";
        if (v < min) return excerpt(text) + " is not >= " + std::to_string(min) + (min == 0 ? " (0: no limit)" : "");
        return "";
      },
      "INT>=" + std::to_string(min));
}

// A finite real number above `min` (or at least it, `inclusive`): nan and inf are refused.
CLI::Validator finite_number(double min, bool inclusive, double scale = 1.0) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) return excerpt(text) + " is not a number";
        if (!std::isfinite(v) || !std::isfinite(v * scale)) return excerpt(text) + " is not a finite number";
        if (inclusive ? v < min : v <= min) {
          return excerpt(text) + " is not " + (inclusive ? ">= " : "> ") + CLI::detail::to_string(min) +
                 (inclusive && min == 0.0 ? " (0: no limit)" : "");
        }
        return "";
      },
      inclusive ? "NUMBER>=0" : "NUMBER>0");
}

}  // namespace

namespace {

// train, eval and probe reach a brat-node over TCP alike.
void add_link_flags(CLI::App& cmd, std::optional<std::string>& secret_file, bool& take_over) {
  cmd.add_option("--secret-file", secret_file,
                 "brat-node over tcp://: the shared secret its HELLOs must answer (a file only you can read)");
  cmd.add_flag("--take-over", take_over,
               "brat-node over tcp://: end another host's session and take the robot (it is told)");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace gaitlab::host;
  CLI::App app{"hostd: trains walking learners on the gaitlab robots (real boards or their emulators)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hostd ") + kHostdVersion);

  TrainArgs train;
  CLI::App* train_cmd = app.add_subcommand("train", "Train a learner on a robot; writes runs/<id>/");
  train_cmd->add_option("--robot", train.robot, "Robot: mega, brat (default: mega)")->check(CLI::IsMember(kRobots));
  train_cmd->add_option("--task", train.task,
                        "Task: mega-balance (mega), brat-walk (brat), walker, walker-ode, hubo-step, hubo-forward (simulated "
                        "only); default: the robot's")
      ->check(CLI::IsMember(kTasks));
  train_cmd->add_option("--learner", train.learner,
                        "Learner: dqn (mega-balance, walker; the default); neat, ars, ddpg (walker, brat-walk); cmac-q "
                        "(hubo-step, hubo-forward; their default)")
      ->check(CLI::IsMember(kLearners));
  train_cmd->add_option("--port", train.connect.port,
                        "Serial device (/dev/ttyUSB0), pty, or tcp://host:port; omit to emulate");
  train_cmd->add_flag("--emulate", train.emulate, "Train on the emulator (the default without --port)");
  train_cmd->add_flag("--in-process", train.connect.in_process,
                      "With --emulate: run the emulator inside hostd instead of over a pty");
  train_cmd->add_flag("--pushes", train.connect.pushes, "Emulated Mega: the world pushes the robot now and then");
  train_cmd->add_option("--baud", train.connect.baud, "Serial baud rate")->check(whole_number(1))->capture_default_str();
  add_link_flags(*train_cmd, train.connect.secret_file, train.connect.take_over);
  train_cmd->add_option("--steps", train.budget.steps,
                        "Step budget; without any budget flag: dqn 3000 steps, neat/ars 20 generations, ddpg 50000 steps, "
                        "cmac-q 100 episodes (trials) or convergence")
      ->check(whole_number(0));
  train_cmd->add_option("--episodes", train.budget.episodes, "Episode budget (0: none)")->check(whole_number(0));
  train_cmd->add_option("--generations", train.budget.generations,
                        "Generation / iteration budget of neat and ars (0: none)")
      ->check(whole_number(0));
  train_cmd->add_option("--minutes", train.budget.minutes, "Wall-time budget in minutes (0: none)")
      ->check(finite_number(0.0, true, 60.0));
  train_cmd->add_option("--threads", train.threads, "Parallel evaluations for neat and ars")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  train_cmd->add_option("--seed", train.seed, "Seed of the learner and the emulator (default: 1)");
  train_cmd->add_option("--run-dir", train.runs_root, "Where runs/<id>/ go")->capture_default_str();
  train_cmd->add_option("--config", train.config_file, "JSON config: {preset, task, <learner>}");
  train_cmd->add_option("--preset", train.preset,
                        "Learner preset (dqn: seed002, modern, walker, pushes; neat: seed004, xor; ars: walker; ddpg: walker, cleanrl; "
                        "cmac-q: seed000)");
  train_cmd->add_option("--resume", train.resume,
                        "Continue the run in this directory from its checkpoint (with its own config; budgets may change)");
  train_cmd->add_flag("--quiet", train.quiet, "No progress output");
  train_cmd->add_option("--init-from", train.init_from,
                        "neat: start from this run's population (e.g. a simulated brat-walk run, for the real robot); "
                        "cmac-q on hubo-forward: add the sagittal agent to this hubo-step run's coronal one");
  train_cmd->add_flag("--ask-distance", train.ask_distance,
                      "brat-walk on a real robot: ask for the distance walked after each episode");

  EvalArgs eval;
  CLI::App* eval_cmd = app.add_subcommand("eval", "Replay a policy.json (or a baseline) on a robot, greedily");
  CLI::Option* policy_opt = eval_cmd->add_option("--policy", eval.policy, "policy.json written by hostd train");
  eval_cmd->add_option("--baseline", eval.baseline,
                       "Instead of a policy: on the Mega " + joined(mega_baseline_names()) + "; on a walker (--task) " +
                           joined(walker_baseline_names()))
      ->excludes(policy_opt);
  eval_cmd->add_option("--port", eval.connect.port, "Serial device or tcp://host:port; omit to emulate");
  eval_cmd->add_flag("--emulate", eval.emulate, "Evaluate on the emulator (the default without --port)");
  eval_cmd->add_flag("--in-process", eval.connect.in_process, "Emulator inside hostd instead of over a pty");
  eval_cmd->add_flag("--pushes", eval.connect.pushes, "Emulated Mega: the world pushes the robot now and then");
  eval_cmd->add_option("--baud", eval.connect.baud, "Serial baud rate")->check(whole_number(1))->capture_default_str();
  add_link_flags(*eval_cmd, eval.connect.secret_file, eval.connect.take_over);
  eval_cmd->add_option("--episodes", eval.episodes, "Episodes to run")->capture_default_str();
  eval_cmd->add_option("--seed", eval.seed, "Seed of the emulator")->capture_default_str();
  eval_cmd->add_option("--config", eval.config_file, "Task config (default: the run's config.json)");
  eval_cmd->add_option("--task", eval.task, "Task (default: the run's, from config.json next to the policy)")
      ->check(CLI::IsMember(kTasks));
  eval_cmd->add_option("--truth", eval.truth_file,
                       "brat-walk against gaitlab-emu's device rig: its --truth file (distance and falls)");
  eval_cmd->add_option("--threads", eval.threads, "walker: episodes evaluated in parallel")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();

  ProbeArgs probe;
  CLI::App* probe_cmd = app.add_subcommand("probe", "Handshake with a board, print its capabilities and one sample");
  probe_cmd->add_option("--port", probe.port, "Serial device, pty or tcp://host:port")->required();
  probe_cmd->add_option("--baud", probe.baud, "Serial baud rate")->check(whole_number(1))->capture_default_str();
  probe_cmd->add_option("--timeout-ms", probe.timeout_ms, "Give up after this long")->capture_default_str();
  probe_cmd->add_flag("--json", probe.json, "Print one JSON object instead of text");
  add_link_flags(*probe_cmd, probe.secret_file, probe.take_over);

  BenchArgs bench;
  CLI::App* bench_cmd = app.add_subcommand("bench", "Benchmarks; each prints one JSON object");
  bench_cmd->add_option("name", bench.name, joined(kBenchmarks))->required()->check(CLI::IsMember(kBenchmarks));
  bench_cmd->add_option("--seconds", bench.seconds, "How long to measure")
      ->check(finite_number(0.0, false))
      ->capture_default_str();
  bench_cmd->add_option("--seeds", bench.seeds, "neat-xor, hubo-trials: seeds 1..N")->check(CLI::Range(1, 1000))->capture_default_str();
  bench_cmd->add_option("--task", bench.task, "hubo-trials: the HUBO task")->capture_default_str();
  bench_cmd->add_option("--step-length", bench.step_length, "hubo-trials: hubo-forward's step length, m (default 0.15)")
      ->check(finite_number(0.0, false, 0.3));
  bench_cmd->add_option("--max-trials", bench.max_trials, "hubo-trials: trials per seed before giving up")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  bench_cmd->add_option("--threads", bench.threads, "neat-xor, ars-walker: parallel evaluations")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  bench_cmd->add_option("--minutes", bench.minutes, "ars-walker: wall-time budget")
      ->check(finite_number(0.0, false, 60.0))
      ->capture_default_str();
  bench_cmd->add_option("--seed", bench.seed, "ars-walker: seed")->capture_default_str();
  bench_cmd->add_option("--config", bench.config_file, "ars-walker: JSON {\"ars\": {...}} over the walker preset");
  bench_cmd->add_flag("--quiet", bench.quiet, "ars-walker, hubo-trials: no progress lines on stderr");
  bench_cmd->add_option("--urdf", bench.urdf, "humanoid-steps: a robot description (default: HUBO's)")->check(CLI::ExistingFile);
  bench_cmd->add_option("--peer", bench.peer_file,
                        "walker-steps: JSON of tools/bench-gymnasium-walker run on this machine, printed side by side");

  CompareArgs compare;
  CLI::App* compare_cmd =
      app.add_subcommand("compare", "Train several learners x seeds on a simulated task; write compare.md and compare.png");
  compare_cmd->add_option("--task", compare.task, "Simulated task")->check(CLI::IsMember({"walker", "walker-ode"}))->capture_default_str();
  compare_cmd->add_option("--learners", compare.learners, "Comma-separated learners")
      ->delimiter(',')
      ->check(CLI::IsMember(kLearners))
      ->capture_default_str();
  compare_cmd->add_option("--seeds", compare.seeds, "Seeds 1..N per learner")->check(CLI::Range(1, 100))->capture_default_str();
  compare_cmd->add_option("--budget-steps", compare.budget_steps, "Env steps per run")
      ->check(whole_number(1))
      ->capture_default_str();
  compare_cmd->add_option("--eval-episodes", compare.eval_episodes, "Held-out episodes judging each final policy")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  compare_cmd->add_option("--threshold", compare.threshold, "Training return that counts as reached (default: solved, 300)");
  compare_cmd->add_option("--threads", compare.threads, "Runs trained side by side")->check(CLI::Range(1, 64))->capture_default_str();
  compare_cmd->add_option("--run-dir", compare.runs_root, "Where the compare directory goes")->capture_default_str();
  compare_cmd->add_flag("--quiet", compare.quiet, "No progress lines");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  try {
    if (*train_cmd) return run_train(train);
    if (*eval_cmd) return run_eval(eval);
    if (*probe_cmd) return run_probe(probe);
    if (*bench_cmd) return run_bench(bench);
    if (*compare_cmd) return run_compare(compare);
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "hostd: %s\n", e.what());
    std::fflush(stdout);
    // The connection attempt still runs on its own thread; nothing it holds needs an orderly end.
    std::_Exit(kExitInterrupted);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "hostd: %s\n", e.what());
    return kExitUsage;
  } catch (const LinkError& e) {
    std::fprintf(stderr, "hostd: %s\n", e.what());
    return kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hostd: %s\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}
