#pragma once
// NEAT (Stanley & Miikkulainen 2002): genomes of node and connection genes with innovation numbers,
// speciation by compatibility distance, explicit fitness sharing, stagnation, elitism, crossover and
// structural mutation. Genomes, their operators and the network are neat_genome.cpp; the population,
// checkpoints and the training loop neat.cpp; the XOR benchmark bench.cpp.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/config/config_error.hpp"
#include "host/env/env.hpp"
#include "host/learn/learner.hpp"
#include "host/learn/rng.hpp"
#include "host/learn/thread_pool.hpp"

namespace gaitlab::host {

struct NeatConfig {
  int population_size = 150;            // genomes per generation (paper: 150)
  bool bias_input = true;               // an extra input fixed at 1.0 (paper's XOR: yes; seed 004: no)
  bool recurrent = false;               // allow cycles; then one activation step per network call
  double initial_weight_range = 1.0;    // initial weights uniform in [-r, r]
  double sigmoid_slope = 4.9;           // steepened sigmoid 1/(1+exp(-slope*x)) (paper: 4.9)
  double c1_excess = 1.0;               // compatibility weight of excess genes (paper: 1.0)
  double c2_disjoint = 1.0;             // compatibility weight of disjoint genes (paper: 1.0)
  double c3_weight = 0.4;               // compatibility weight of mean weight difference (paper: 0.4)
  int normalize_min_genes = 20;         // N = 1 when both genomes have fewer genes (paper: 20)
  double compat_threshold = 3.0;        // delta_t, the species threshold (paper: 3.0)
  int target_species = 0;               // > 0: nudge delta_t each generation towards this many species
  double threshold_step = 0.3;          // how far delta_t moves per generation when adapting
  double threshold_min = 0.3;           // delta_t never adapts below this
  int stagnation_generations = 15;      // species not improving this long are removed (paper: 15)
  int elitism_min_size = 6;             // species with at least this many members keep their champion (> 5)
  double survival_fraction = 0.2;       // top fraction of each species that may become parents
  double mutate_only_fraction = 0.25;   // offspring made by mutation alone, no crossover (paper: 25%)
  double interspecies_mating = 0.001;   // chance the second parent comes from another species (paper)
  double disabled_inherit = 0.75;       // chance a gene disabled in either parent stays disabled (paper)
  double weight_mutation_prob = 0.8;    // chance a genome's weights are mutated (paper: 80%)
  double weight_gene_rate = 1.0;        // per weight of a mutated genome: chance it is touched at all
  double weight_perturb_prob = 0.9;     // per weight: perturb (else replace) (paper: 90%)
  double weight_perturb_power = 2.0;    // perturbation: weight += N(0, 1) * power (ours, tuned on XOR)
  double weight_replace_range = 2.0;    // replacement: uniform in [-r, r] (ours)
  double weight_max = 3.0;              // weights are clamped to [-max, max] (ours: keeps 4.9x sigmoids out of saturation)
  double add_node_prob = 0.03;          // chance of an add-node mutation (paper: 3%)
  double add_connection_prob = 0.05;    // chance of an add-connection mutation (paper: 5%; 30% large pops)
  double toggle_enable_prob = 0.0;      // chance one random connection flips enabled/disabled
  int add_connection_attempts = 20;     // random node pairs tried before giving up on add-connection
  int max_episode_steps = 2000;         // train_neat: cap on one genome's evaluation episode
  int checkpoint_every_generations = 1; // train_neat: generations between checkpoints (and at the end)
};

// "xor" (the paper's XOR setup; the struct defaults) or "seed004" (seed 004's walker NEAT: mutation
// rate 0.01, no bias, no hidden layer, inputs fully connected to outputs); else ConfigError.
NeatConfig neat_preset(const std::string& name);
// Overrides fields of base from j (keys as in to_json); errors name "neat.<key>" and the value.
NeatConfig neat_config_from_json(const nlohmann::json& j, NeatConfig base);
nlohmann::json to_json(const NeatConfig& config);

enum class NeatNodeType { kInput, kBias, kHidden, kOutput };

struct NeatNodeGene {
  int id = 0;
  NeatNodeType type = NeatNodeType::kHidden;
};

struct NeatConnGene {
  int in = 0;
  int out = 0;
  double weight = 0.0;
  bool enabled = true;
  int innovation = 0;
};

struct Genome {
  std::vector<NeatNodeGene> nodes;   // sorted by id
  std::vector<NeatConnGene> conns;   // sorted by innovation
  double fitness = 0.0;
  int species = -1;                  // id of the species it was placed in (-1: not yet)

  int hidden_count() const;
  int enabled_count() const;
};

nlohmann::json to_json(const Genome& genome);
Genome genome_from_json(const nlohmann::json& j);

// c1*E/N + c2*D/N + c3*W, with N the larger gene count (1 below normalize_min_genes) and W the mean
// absolute weight difference of matching genes.
double compatibility_distance(const Genome& a, const Genome& b, const NeatConfig& config);

// Same structural mutation within one generation => same innovation number / node id.
class InnovationTracker {
 public:
  InnovationTracker() = default;
  InnovationTracker(int next_node_id, int next_innovation)
      : next_node_id_(next_node_id), next_innovation_(next_innovation) {}
  int connection(int in, int out);
  // Splitting the connection with this innovation: {new node id, in-innovation, out-innovation}.
  struct Split {
    int node_id;
    int in_innovation;
    int out_innovation;
  };
  Split split(int innovation);
  int fresh_node() { return next_node_id_++; }
  void new_generation();
  int next_node_id() const { return next_node_id_; }
  int next_innovation() const { return next_innovation_; }

 private:
  int next_node_id_ = 0;
  int next_innovation_ = 0;
  std::map<std::pair<int, int>, int> connections_;
  std::map<int, Split> splits_;
};

// The operators, free so tests can drive them on hand-made genomes. `fitter` is the first parent.
Genome neat_crossover(const Genome& fitter, const Genome& other, const NeatConfig& config, Rng& rng);
// Splits a random enabled connection: old disabled, in->new weight 1, new->out the old weight.
// Returns false when the genome has no enabled connection.
bool neat_add_node(Genome& genome, InnovationTracker& tracker, Rng& rng);
bool neat_add_connection(Genome& genome, const NeatConfig& config, InnovationTracker& tracker, Rng& rng);
void neat_mutate_weights(Genome& genome, const NeatConfig& config, Rng& rng);

// A genome as a runnable network. Feed-forward: one full pass in topological order per activate().
// Recurrent: every node reads the previous step's values, one step per activate(); reset() clears.
class NeatNetwork {
 public:
  NeatNetwork(const Genome& genome, int inputs, int outputs, bool bias, bool recurrent, double slope);
  static NeatNetwork from_policy(const nlohmann::json& policy);  // throws ConfigError when malformed
  std::vector<double> activate(const std::vector<double>& inputs);
  void reset();
  int input_count() const { return inputs_; }
  int output_count() const { return outputs_; }

 private:
  struct Incoming {
    int node;
    int from;
    double weight;
  };
  int inputs_;
  int outputs_;
  bool bias_;
  bool recurrent_;
  double slope_;
  std::vector<int> order_;            // non-input nodes, topologically sorted (feed-forward)
  std::vector<std::vector<Incoming>> in_;  // per compact node index
  std::vector<double> values_;
  std::vector<double> next_;
  std::vector<int> output_index_;
};

// One step of env driven by net from obs: continuous tasks take output o as the action 2o - 1
// (the sigmoid's 0..1 onto -1..1), discrete tasks the index of the largest output.
StepResult neat_step(NeatNetwork& net, Env& env, const std::vector<float>& obs);

struct GenerationStats {
  int generation = 0;         // from 1
  double best_fitness = 0.0;  // best of this generation
  double mean_fitness = 0.0;
  int species = 0;
  int best_hidden = 0;        // hidden nodes of this generation's best genome
  int best_connections = 0;   // its enabled connections
  size_t best_index = 0;      // its index in the population evaluated
  double threshold = 0.0;     // delta_t used for this generation
  int64_t evaluations = 0;    // total so far
};

class Neat {
 public:
  using Fitness = std::function<double(NeatNetwork&, size_t)>;

  Neat(const NeatConfig& config, int inputs, int outputs, uint64_t seed);

  // Evaluates every genome with fitness(network, genome_index) on the pool's workers (the result
  // does not depend on how many), then speciates and reproduces.
  GenerationStats epoch(const Fitness& fitness, WorkerPool& pool);

  const Genome& best() const { return best_; }  // best genome ever evaluated
  const std::vector<Genome>& population() const { return population_; }
  NeatNetwork network(const Genome& genome) const;
  int generation() const { return generation_; }
  const NeatConfig& config() const { return config_; }

  // Population, species, innovation counters, RNG and best: restore() resumes the exact generation.
  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);
  // {"learner":"neat","inputs","outputs","bias","recurrent","slope","genome":{...}}
  nlohmann::json policy() const;

 private:
  struct Species {
    int id;
    Genome representative;
    double best_fitness;
    int last_improved;  // generation
    std::vector<size_t> members;
  };

  NeatConfig config_;
  int inputs_;
  int outputs_;
  Rng rng_;
  InnovationTracker tracker_;
  std::vector<Genome> population_;
  std::vector<Species> species_;
  Genome best_;
  bool have_best_ = false;
  int generation_ = 0;
  int next_species_id_ = 0;
  double threshold_;
  int64_t evaluations_ = 0;

  void speciate();
  void reproduce();
  void mutate(Genome& child);
};

// Fitness = episode return on an Env of the factory (one Env per genome, all built from the same
// per-generation seed). Continuous actions: output o -> 2o-1; discrete: argmax. ctx.on_episode once
// per generation; episodes counted as evaluations. Checkpoint and policy per config and at the end.
void train_neat(const EnvFactory& make_env, const NeatConfig& config, uint64_t seed, TrainContext& ctx,
                int threads, const nlohmann::json* resume_from = nullptr);

}  // namespace gaitlab::host
