// NEAT: the operators on hand-made genomes, both kinds of network, XOR, and the guarantees a run
// relies on (determinism, parallel == serial, checkpoint resume, config errors).
#include <catch2/catch.hpp>

#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "host/learn/bench.hpp"
#include "host/learn/neat.hpp"
#include "host/learn/thread_pool.hpp"

namespace gh = gaitlab::host;

namespace {

gh::Genome make_genome(std::vector<gh::NeatNodeGene> nodes, std::vector<gh::NeatConnGene> conns) {
  gh::Genome g;
  g.nodes = std::move(nodes);
  g.conns = std::move(conns);
  return g;
}

const gh::NeatNodeGene kIn0{0, gh::NeatNodeType::kInput};
const gh::NeatNodeGene kIn1{1, gh::NeatNodeType::kInput};

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-4.9 * x)); }

double xor_fitness(gh::NeatNetwork& net) {
  static const double kCases[4][3] = {{0, 0, 0}, {0, 1, 1}, {1, 0, 1}, {1, 1, 0}};
  double error = 0.0;
  for (const auto& c : kCases) error += std::abs(net.activate({c[0], c[1]})[0] - c[2]);
  return (4.0 - error) * (4.0 - error);
}

std::vector<gh::GenerationStats> run_xor(gh::Neat& neat, int generations, int threads) {
  std::vector<gh::GenerationStats> out;
  gh::WorkerPool pool(threads);
  for (int i = 0; i < generations; ++i) {
    out.push_back(neat.epoch([](gh::NeatNetwork& net, size_t) { return xor_fitness(net); }, pool));
  }
  return out;
}

void check_same(const gh::GenerationStats& a, const gh::GenerationStats& b) {
  CHECK(a.generation == b.generation);
  CHECK(a.best_fitness == b.best_fitness);
  CHECK(a.mean_fitness == b.mean_fitness);
  CHECK(a.species == b.species);
  CHECK(a.best_hidden == b.best_hidden);
  CHECK(a.best_connections == b.best_connections);
  CHECK(a.best_index == b.best_index);
}

}  // namespace

TEST_CASE("compatibility distance counts excess, disjoint and mean weight difference") {
  const gh::Genome a = make_genome({}, {{0, 2, 0.5, true, 1}, {1, 2, 1.0, true, 2}, {0, 3, -0.5, true, 4}});
  const gh::Genome b = make_genome(
      {}, {{0, 2, 0.0, true, 1}, {1, 3, 1.0, true, 3}, {3, 2, 2.0, true, 5}, {1, 2, 1.0, false, 6}});
  // matching: 1 (|0.5 - 0| = 0.5); disjoint: 2, 3, 4; excess: 5, 6 (beyond a's last, 4).
  gh::NeatConfig config;
  CHECK(gh::compatibility_distance(a, b, config) == Approx(1.0 * 2 + 1.0 * 3 + 0.4 * 0.5));
  CHECK(gh::compatibility_distance(b, a, config) == Approx(5.2));
  config.normalize_min_genes = 0;  // now N = 4, the larger genome
  CHECK(gh::compatibility_distance(a, b, config) == Approx(2.0 / 4 + 3.0 / 4 + 0.2));
  config.c1_excess = 0.0;
  CHECK(gh::compatibility_distance(a, b, config) == Approx(3.0 / 4 + 0.2));
  CHECK(gh::compatibility_distance(a, a, config) == Approx(0.0));
}

TEST_CASE("crossover takes matching genes at random and the rest from the fitter parent") {
  const gh::NeatNodeGene out{2, gh::NeatNodeType::kOutput};
  const gh::NeatNodeGene hidden{3, gh::NeatNodeType::kHidden};
  const gh::Genome fitter = make_genome({kIn0, kIn1, out, hidden},
                                        {{0, 2, 1.0, true, 1}, {1, 2, 1.0, false, 2}, {0, 3, 1.0, true, 4}, {3, 2, 1.0, true, 7}});
  const gh::Genome other = make_genome({kIn0, kIn1, out}, {{0, 2, -1.0, true, 1}, {1, 2, -1.0, true, 2}, {1, 0, -1.0, true, 3},
                                                           {1, 2, -1.0, true, 5}});
  gh::NeatConfig config;
  gh::Rng rng = gh::make_rng(7);
  int from_other = 0;
  int gene2_disabled = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    const gh::Genome child = gh::neat_crossover(fitter, other, config, rng);
    REQUIRE(child.conns.size() == 4);
    CHECK(child.conns[0].innovation == 1);
    CHECK(child.conns[1].innovation == 2);
    CHECK(child.conns[2].innovation == 4);  // disjoint, fitter's
    CHECK(child.conns[3].innovation == 7);  // excess, fitter's
    CHECK(child.conns[2].weight == 1.0);
    CHECK(child.conns[3].weight == 1.0);
    CHECK(child.conns[0].enabled);          // enabled in both parents: stays enabled
    if (child.conns[0].weight == -1.0) ++from_other;
    if (!child.conns[1].enabled) ++gene2_disabled;
    CHECK(child.nodes.size() == fitter.nodes.size());
  }
  CHECK(from_other / static_cast<double>(trials) == Approx(0.5).margin(0.04));
  CHECK(gene2_disabled / static_cast<double>(trials) == Approx(0.75).margin(0.04));
}

TEST_CASE("add node splits a connection: old disabled, in-weight 1, out-weight the old one") {
  gh::Genome g = make_genome({kIn0, {1, gh::NeatNodeType::kOutput}}, {{0, 1, 0.7, true, 0}});
  gh::InnovationTracker tracker(2, 1);
  gh::Rng rng = gh::make_rng(1);
  REQUIRE(gh::neat_add_node(g, tracker, rng));
  REQUIRE(g.conns.size() == 3);
  CHECK_FALSE(g.conns[0].enabled);
  CHECK(g.conns[1].in == 0);
  CHECK(g.conns[1].out == 2);
  CHECK(g.conns[1].weight == 1.0);
  CHECK(g.conns[1].innovation == 1);
  CHECK(g.conns[2].in == 2);
  CHECK(g.conns[2].out == 1);
  CHECK(g.conns[2].weight == 0.7);
  CHECK(g.conns[2].innovation == 2);
  CHECK(g.hidden_count() == 1);
  // Nothing left enabled to split but the two new genes; with none enabled it refuses.
  for (auto& c : g.conns) c.enabled = false;
  CHECK_FALSE(gh::neat_add_node(g, tracker, rng));
}

TEST_CASE("the same structural mutation in one generation reuses innovation numbers") {
  const gh::Genome base = make_genome({kIn0, {1, gh::NeatNodeType::kOutput}}, {{0, 1, 0.7, true, 0}});
  gh::InnovationTracker tracker(2, 1);
  gh::Rng rng = gh::make_rng(3);
  gh::Genome a = base;
  gh::Genome b = base;
  REQUIRE(gh::neat_add_node(a, tracker, rng));
  REQUIRE(gh::neat_add_node(b, tracker, rng));
  CHECK(a.nodes.back().id == b.nodes.back().id);
  CHECK(a.conns[1].innovation == b.conns[1].innovation);
  CHECK(a.conns[2].innovation == b.conns[2].innovation);

  // The only connection left to add without a cycle is 0 -> 1 (its old gene exists but: disabled
  // genes count as existing, so drop it first).
  gh::Genome c = make_genome({kIn0, {1, gh::NeatNodeType::kOutput}, {2, gh::NeatNodeType::kHidden}},
                             {{0, 2, 1.0, true, 1}, {2, 1, 1.0, true, 2}});
  gh::Genome d = c;
  gh::NeatConfig config;
  config.add_connection_attempts = 1000;
  REQUIRE(gh::neat_add_connection(c, config, tracker, rng));
  REQUIRE(gh::neat_add_connection(d, config, tracker, rng));
  REQUIRE(c.conns.size() == 3);
  CHECK(c.conns.back().in == 0);
  CHECK(c.conns.back().out == 1);
  CHECK(c.conns.back().innovation == d.conns.back().innovation);
  CHECK_FALSE(gh::neat_add_connection(c, config, tracker, rng));  // feed-forward and full: nothing left

  // A new generation: the same mutation is a new innovation.
  tracker.new_generation();
  gh::Genome e = base;
  REQUIRE(gh::neat_add_node(e, tracker, rng));
  CHECK(e.nodes.back().id != a.nodes.back().id);
  CHECK(e.conns[1].innovation > a.conns[2].innovation);
}

TEST_CASE("feed-forward evaluation follows the topological order of a hand-made net") {
  // inputs 0, 1; bias 2; output 3; hidden 4 (fed by 0 and 1, feeding 3); 1 -> 3 direct.
  const gh::Genome g = make_genome({kIn0, kIn1, {2, gh::NeatNodeType::kBias}, {3, gh::NeatNodeType::kOutput},
                                    {4, gh::NeatNodeType::kHidden}},
                                   {{4, 3, 2.0, true, 7}, {0, 4, 0.5, true, 5}, {1, 4, -1.0, true, 6},
                                    {2, 3, -0.3, true, 1}, {1, 3, 0.8, true, 2}, {0, 3, 9.0, false, 0}});
  gh::NeatNetwork net(g, 2, 1, true, false, 4.9);
  for (const auto& [x0, x1] : std::vector<std::pair<double, double>>{{0, 0}, {1, 0}, {0.3, 0.9}}) {
    const double h = sigmoid(0.5 * x0 - 1.0 * x1);
    const double expected = sigmoid(2.0 * h - 0.3 + 0.8 * x1);
    const auto out = net.activate({x0, x1});
    REQUIRE(out.size() == 1);
    CHECK(out[0] == Approx(expected).epsilon(1e-12));
  }
  CHECK_THROWS_AS(net.activate({1.0}), gh::ConfigError);

  gh::Genome cyclic = g;
  cyclic.conns.push_back({3, 4, 1.0, true, 8});
  CHECK_THROWS_AS(gh::NeatNetwork(cyclic, 2, 1, true, false, 4.9), gh::ConfigError);
}

TEST_CASE("recurrent evaluation takes one activation step per call and keeps its state") {
  // input 0 -> hidden 2 -> output 1, output 1 -> itself.
  const gh::Genome g = make_genome({kIn0, {1, gh::NeatNodeType::kOutput}, {2, gh::NeatNodeType::kHidden}},
                                   {{0, 2, 1.5, true, 1}, {2, 1, 2.0, true, 2}, {1, 1, -1.0, true, 3}});
  gh::NeatNetwork net(g, 1, 1, false, true, 4.9);
  const double x = 0.4;
  // Step 1: the output still sees the hidden node's initial 0.
  const double out1 = sigmoid(2.0 * 0.0 - 1.0 * 0.0);
  const double h1 = sigmoid(1.5 * x);
  const double out2 = sigmoid(2.0 * h1 - 1.0 * out1);
  const double out3 = sigmoid(2.0 * h1 - 1.0 * out2);
  CHECK(net.activate({x})[0] == Approx(out1).epsilon(1e-12));
  CHECK(net.activate({x})[0] == Approx(out2).epsilon(1e-12));
  CHECK(net.activate({x})[0] == Approx(out3).epsilon(1e-12));
  net.reset();
  CHECK(net.activate({x})[0] == Approx(out1).epsilon(1e-12));
}

TEST_CASE("xor is solved for a few seeds within 100 generations") {
  const gh::NeatConfig config = gh::neat_preset("xor");
  for (uint64_t seed : {1u, 2u, 3u}) {
    int64_t evaluations = 0;
    const int generation = gh::neat_xor_run(config, seed, 1, 100, &evaluations);
    INFO("seed " << seed);
    CHECK(generation > 0);
    CHECK(evaluations == static_cast<int64_t>(generation) * config.population_size);
  }
}

TEST_CASE("the same seed gives the same first generations, another seed does not") {
  const gh::NeatConfig config = gh::neat_preset("xor");
  gh::Neat a(config, 2, 1, 11);
  gh::Neat b(config, 2, 1, 11);
  gh::Neat c(config, 2, 1, 12);
  const auto sa = run_xor(a, 3, 1);
  const auto sb = run_xor(b, 3, 1);
  const auto sc = run_xor(c, 3, 1);
  for (size_t i = 0; i < sa.size(); ++i) check_same(sa[i], sb[i]);
  CHECK(a.checkpoint() == b.checkpoint());
  CHECK(sa[0].mean_fitness != sc[0].mean_fitness);
}

TEST_CASE("parallel evaluation on two threads equals serial evaluation") {
  const gh::NeatConfig config = gh::neat_preset("xor");
  gh::Neat serial(config, 2, 1, 5);
  gh::Neat parallel(config, 2, 1, 5);
  const auto ss = run_xor(serial, 8, 1);
  const auto sp = run_xor(parallel, 8, 2);
  for (size_t i = 0; i < ss.size(); ++i) check_same(ss[i], sp[i]);
  CHECK(serial.checkpoint().dump() == parallel.checkpoint().dump());
}

TEST_CASE("checkpoint then restore continues with the generation the uninterrupted run makes") {
  const gh::NeatConfig config = gh::neat_preset("xor");
  gh::Neat whole(config, 2, 1, 9);
  run_xor(whole, 6, 1);
  // Through text, as a run's checkpoint file would go.
  const nlohmann::json saved = nlohmann::json::parse(whole.checkpoint().dump());
  const auto rest = run_xor(whole, 6, 1);

  gh::Neat resumed(config, 2, 1, 12345);  // a different seed: everything must come from the checkpoint
  resumed.restore(saved);
  CHECK(resumed.generation() == 6);
  const auto again = run_xor(resumed, 6, 1);
  for (size_t i = 0; i < rest.size(); ++i) check_same(rest[i], again[i]);
  CHECK(whole.checkpoint().dump() == resumed.checkpoint().dump());

  gh::Neat wrong_shape(config, 3, 1, 9);
  CHECK_THROWS_AS(wrong_shape.restore(saved), gh::ConfigError);
}

TEST_CASE("the policy rebuilds the best genome's network") {
  gh::Neat neat(gh::neat_preset("xor"), 2, 1, 4);
  run_xor(neat, 5, 1);
  gh::NeatNetwork replay = gh::NeatNetwork::from_policy(nlohmann::json::parse(neat.policy().dump()));
  gh::NeatNetwork direct = neat.network(neat.best());
  CHECK(xor_fitness(replay) == xor_fitness(direct));
  CHECK(xor_fitness(replay) == neat.best().fitness);
  CHECK_THROWS_AS(gh::NeatNetwork::from_policy(nlohmann::json{{"learner", "dqn"}}), gh::ConfigError);
}

TEST_CASE("config errors name the key and the value") {
  const gh::NeatConfig base = gh::neat_preset("xor");
  auto message = [&](const nlohmann::json& j) {
    try {
      gh::neat_config_from_json(j, base);
    } catch (const gh::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(message({{"add_node_prob", 1.5}}), Catch::Contains("neat.add_node_prob") && Catch::Contains("1.5"));
  CHECK_THAT(message({{"population_size", 1}}), Catch::Contains("neat.population_size") && Catch::Contains("1"));
  CHECK_THAT(message({{"recurrent", "yes"}}), Catch::Contains("neat.recurrent") && Catch::Contains("\"yes\""));
  CHECK_THAT(message({{"delta", 3}}), Catch::Contains("neat.delta") && Catch::Contains("unknown key"));
  CHECK_THROWS_WITH(gh::neat_preset("paper"), Catch::Contains("paper"));
  const gh::NeatConfig seed004 = gh::neat_preset("seed004");
  CHECK_FALSE(seed004.bias_input);
  CHECK(seed004.add_node_prob == 0.01);
  // to_json and back is the identity.
  const gh::NeatConfig round = gh::neat_config_from_json(gh::to_json(seed004), base);
  CHECK(gh::to_json(round) == gh::to_json(seed004));
}

TEST_CASE("parallel map keeps results in index order and rethrows an item's exception") {
  const auto squares = gh::parallel_map(100, 2, [](size_t i) { return static_cast<int>(i * i); });
  REQUIRE(squares.size() == 100);
  for (size_t i = 0; i < squares.size(); ++i) CHECK(squares[i] == static_cast<int>(i * i));
  CHECK_THROWS_AS(gh::parallel_map(10, 2,
                                   [](size_t i) {
                                     if (i == 7) throw std::runtime_error("item 7");
                                     return 0;
                                   }),
                  std::runtime_error);
}

TEST_CASE("a worker pool runs batch after batch on the same threads, and survives a throwing item") {
  gh::WorkerPool pool(2);
  CHECK(pool.threads() == 2);
  std::set<std::thread::id> ids;  // over every batch: a pool that respawned threads would exceed 2
  std::mutex ids_mutex;
  for (int batch = 0; batch < 50; ++batch) {
    const auto out = pool.map(64, [&](size_t i) {
      {
        const std::lock_guard<std::mutex> lock(ids_mutex);
        ids.insert(std::this_thread::get_id());
      }
      return static_cast<int>(i) + batch;
    });
    REQUIRE(out.size() == 64);
    for (size_t i = 0; i < out.size(); ++i) CHECK(out[i] == static_cast<int>(i) + batch);
  }
  CHECK(ids.size() <= 2);
  CHECK(ids.count(std::this_thread::get_id()) == 0);  // the caller only waits
  CHECK_THROWS_AS(pool.map(8,
                           [](size_t i) {
                             if (i == 3) throw std::runtime_error("item 3");
                             return 1;
                           }),
                  std::runtime_error);
  const auto after = pool.map(8, [](size_t i) { return static_cast<int>(2 * i); });
  CHECK(after[7] == 14);
  gh::WorkerPool inline_pool(1);
  const auto caller = std::this_thread::get_id();
  const auto where = inline_pool.map(3, [&](size_t) { return std::this_thread::get_id() == caller ? 1 : 0; });
  CHECK(where == std::vector<int>{1, 1, 1});
}

namespace {

// Reward for steering a 1-D point towards +0.5: a continuous task a NEAT genome can improve on.
class TargetEnv : public gh::Env {
 public:
  explicit TargetEnv(uint64_t seed) : start_(static_cast<float>(seed % 7) / 10.0f) {}
  const gh::EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override {
    x_ = start_;
    t_ = 0;
    return {x_};
  }
  gh::StepResult step(const std::vector<float>& action) override {
    gh::StepResult r;
    x_ += 0.1f * action.at(0);
    r.reward = -std::abs(x_ - 0.5f);
    r.obs = {x_};
    r.truncated = ++t_ >= 20;
    return r;
  }

 private:
  gh::EnvSpec spec_{"target", 1, 0, 1, 0.0};
  float start_;
  float x_ = 0.0f;
  int t_ = 0;
};

class RecordingContext : public gh::TrainContext {
 public:
  explicit RecordingContext(int64_t generations) : generations_(generations) {}
  bool should_stop(int64_t, int64_t) const override { return false; }
  bool should_stop(int64_t, int64_t, int64_t generations) const override { return generations >= generations_; }
  void on_episode(const gh::EpisodeStats& stats) override { episodes.push_back(stats); }
  void save_checkpoint(const nlohmann::json& state) override { checkpoint = state; }
  void save_policy(const nlohmann::json& p) override { policy = p; }
  std::vector<gh::EpisodeStats> episodes;
  nlohmann::json checkpoint;
  nlohmann::json policy;

 private:
  int64_t generations_;
};

}  // namespace

TEST_CASE("train_neat reports once per generation, saves a policy and resumes its checkpoint") {
  gh::NeatConfig config = gh::neat_preset("seed004");
  config.population_size = 20;
  const gh::EnvFactory factory = [](uint64_t seed) { return std::make_unique<TargetEnv>(seed); };

  RecordingContext whole(6);
  gh::train_neat(factory, config, 3, whole, 2);
  REQUIRE(whole.episodes.size() == 6);
  CHECK(whole.episodes.back().extra.at("generation") == 6);
  CHECK(whole.episodes.back().total_steps == 6 * 20 * 20);
  CHECK(whole.episodes.back().generations == 6);  // what --generations and the progress bar count
  CHECK(whole.episodes.back().total_episodes == 6 * 20);
  CHECK(whole.policy.at("learner") == "neat");
  gh::NeatNetwork net = gh::NeatNetwork::from_policy(whole.policy);
  CHECK(net.input_count() == 1);
  CHECK(net.output_count() == 1);

  RecordingContext first(3);
  gh::train_neat(factory, config, 3, first, 1);
  RecordingContext second(6);
  const nlohmann::json saved = nlohmann::json::parse(first.checkpoint.dump());
  gh::train_neat(factory, config, 3, second, 1, &saved);
  REQUIRE(second.episodes.size() == 3);
  CHECK(second.episodes.back().generations == 6);
  for (size_t i = 0; i < 3; ++i) {
    CHECK(second.episodes[i].episode_return == whole.episodes[i + 3].episode_return);
    CHECK(second.episodes[i].extra == whole.episodes[i + 3].extra);
  }
  CHECK(second.checkpoint.dump() == whole.checkpoint.dump());
}

TEST_CASE("the xor benchmark reports every field and counts what it solved") {
  const nlohmann::json r = gh::bench_neat_xor(3, 1, 100);
  CHECK(r.at("bench") == "neat-xor");
  CHECK(r.at("seeds") == 3);
  CHECK(r.at("solved") == 3);  // seeds 1..3, as in the smoke test above
  CHECK(r.at("generations_median").get<double>() >= 1.0);
  CHECK(r.at("generations_worst").get<int>() >= r.at("generations_median").get<double>());
  CHECK(r.at("evaluations_median").get<double>() == Approx(r.at("generations_median").get<double>() * 150));
  CHECK(r.at("evaluations_per_s").get<double>() > 0.0);
  CHECK(r.at("wall_s").get<double>() > 0.0);
}

TEST_CASE("a recurrent population evolves cycles and still evaluates them step by step") {
  gh::NeatConfig config = gh::neat_preset("xor");
  config.recurrent = true;
  config.add_connection_prob = 0.5;
  gh::Neat neat(config, 2, 1, 21);
  run_xor(neat, 5, 2);
  int cyclic = 0;
  for (const auto& g : neat.population()) {
    try {
      gh::NeatNetwork ff(g, 2, 1, true, false, 4.9);
    } catch (const gh::ConfigError&) {
      ++cyclic;
      gh::NeatNetwork rec = neat.network(g);
      const double out = rec.activate({1.0, 0.0})[0];
      CHECK(out > 0.0);
      CHECK(out < 1.0);
    }
  }
  CHECK(cyclic > 0);
}
