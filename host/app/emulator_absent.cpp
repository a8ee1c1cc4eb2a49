// hostd without the emulator (GAITLAB_HOSTD_EMULATOR=OFF: the Pi build, which has no ODE). In place
// of tasks.cpp, inprocess_transport.cpp and emulator_wired.cpp: the same functions, each refusing
// with the message that names what was asked for. commands.cpp checks up front, so these are
// reached only by a path that forgot to; they must still never pretend to work.
#include "host/app/brat_backends.hpp"
#include "host/app/emulator_support.hpp"
#include "host/app/hubo_runs.hpp"
#include "host/app/inprocess_transport.hpp"
#include "host/app/tasks.hpp"
#include "host/config/config_error.hpp"

namespace gaitlab::host {

namespace {
constexpr const char* kInProcess = "--in-process (and --robot brat without --port, which runs in-process)";
}

void require_emulator(const std::string& request, const std::string& instead) {
  throw ConfigError(request + " needs the emulator, and this hostd was built without it (the Pi build); " + instead);
}

EnvFactory simulated_task_factory(const std::string& task, const std::string& learner) {
  (void)learner;
  require_emulator("task \"" + task + "\"");
  return {};
}

void train_simulated(const TrainConfig& config, uint64_t seed, TrainContext& ctx, int threads,
                     const nlohmann::json* resume_from) {
  (void)seed;
  (void)ctx;
  (void)threads;
  (void)resume_from;
  require_emulator("task \"" + config.task + "\"");
}

nlohmann::json bench_simulated_steps(double seconds) {
  (void)seconds;
  require_emulator("bench \"walker-steps\"");
  return {};
}

nlohmann::json bench_humanoid_steps(double seconds, const std::optional<std::filesystem::path>& urdf) {
  (void)seconds;
  (void)urdf;
  require_emulator("bench \"humanoid-steps\"");
  return {};
}

nlohmann::json bench_hubo_trials(const std::string& task, double step_length_m, int seeds, int max_trials, FILE* progress) {
  (void)task;
  (void)step_length_m;
  (void)seeds;
  (void)max_trials;
  (void)progress;
  require_emulator("bench \"hubo-trials\"");
  return {};
}

void train_hubo(const TrainConfig& config, uint64_t seed, TrainContext& ctx, const nlohmann::json* resume_from) {
  (void)seed;
  (void)ctx;
  (void)resume_from;
  require_emulator("task \"" + config.task + "\"");
}

nlohmann::json init_hubo_checkpoint(const std::filesystem::path& from, const TrainConfig& config) {
  (void)from;
  require_emulator("task \"" + config.task + "\"");
  return {};
}

nlohmann::json evaluate_hubo_policy(const nlohmann::json& policy, const TrainConfig& config, int episodes) {
  (void)policy;
  (void)episodes;
  require_emulator("task \"" + config.task + "\"");
  return {};
}

HuboRunSummary finish_hubo_run(const RunDir& run, const TrainConfig& config, uint64_t seed, FILE* progress) {
  (void)run;
  (void)seed;
  (void)progress;
  require_emulator("task \"" + config.task + "\"");
  return {};
}

std::unique_ptr<Transport> make_inprocess_transport(const std::string& robot, uint64_t seed,
                                                    EmulatorAccess** access, bool pushes) {
  (void)robot;
  (void)seed;
  (void)access;
  (void)pushes;
  require_emulator(kInProcess, kGivePortOrWorkstation);
  return nullptr;
}

double mega_truth_tilt_deg(EmulatorAccess& emulator) {
  (void)emulator;
  require_emulator("the emulated Mega's ground truth");
  return 0.0;
}

WalkTruth EmulatorWalkOracle::truth() {
  require_emulator("brat-walk's ground truth from the in-process emulator", kGivePortOrWorkstation);
  return {};
}

void EmulatorWalkOracle::reset_world(uint64_t seed) {
  (void)seed;
  require_emulator("standing the emulated BRAT up", kGivePortOrWorkstation);
}

}  // namespace gaitlab::host
