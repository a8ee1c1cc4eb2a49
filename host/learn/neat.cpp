// NEAT's training, CleanRL order: presets and config parsing, the population (evaluate, speciate,
// reproduce), checkpoints and the policy, then the training loop. Genomes, their operators and the
// network are neat_genome.cpp; the XOR benchmark is bench.cpp.
#include "host/learn/neat.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "host/config/config_fields.hpp"
#include "host/learn/thread_pool.hpp"

namespace gaitlab::host {

// ---------------------------------------------------------------------------------------------
// Config
// ---------------------------------------------------------------------------------------------

NeatConfig neat_preset(const std::string& name) {
  if (name == "xor") return NeatConfig{};  // the struct defaults are the paper's XOR setup
  if (name == "seed004") {
    // Seed 004's walker network: 24 inputs fully connected to 4 outputs, 28 nodes, 96 connections,
    // so no bias node and no hidden layer; its single "mutation rate 0.01" is read as the rate of
    // every structural mutation. With 96 genes the distance is normalised by N = 96 and delta_t = 3
    // would leave one species, so the threshold adapts towards 10 species (ours).
    NeatConfig c;
    c.bias_input = false;
    c.add_node_prob = 0.01;
    c.add_connection_prob = 0.01;
    c.toggle_enable_prob = 0.01;
    c.target_species = 10;
    return c;
  }
  throw ConfigError("neat.preset: \"" + name + "\" is not a known preset (known: xor, seed004)");
}

namespace {

const ConfigFields<NeatConfig>& neat_fields() {
  using namespace config_range;
  static const ConfigFields<NeatConfig> fields =
      ConfigFields<NeatConfig>("neat")
          .integer("population_size", &NeatConfig::population_size, 2, config_limit::kMaxPopulation)
          .boolean("bias_input", &NeatConfig::bias_input)
          .boolean("recurrent", &NeatConfig::recurrent)
          .number("initial_weight_range", &NeatConfig::initial_weight_range, non_negative, "is not >= 0")
          .number("sigmoid_slope", &NeatConfig::sigmoid_slope, positive, "is not > 0")
          .number("c1_excess", &NeatConfig::c1_excess, non_negative, "is not >= 0")
          .number("c2_disjoint", &NeatConfig::c2_disjoint, non_negative, "is not >= 0")
          .number("c3_weight", &NeatConfig::c3_weight, non_negative, "is not >= 0")
          .integer("normalize_min_genes", &NeatConfig::normalize_min_genes, 0)
          .number("compat_threshold", &NeatConfig::compat_threshold, positive, "is not > 0")
          .integer("target_species", &NeatConfig::target_species, 0)
          .number("threshold_step", &NeatConfig::threshold_step, non_negative, "is not >= 0")
          .number("threshold_min", &NeatConfig::threshold_min, positive, "is not > 0")
          .integer("stagnation_generations", &NeatConfig::stagnation_generations, 1)
          .integer("elitism_min_size", &NeatConfig::elitism_min_size, 1)
          .number("survival_fraction", &NeatConfig::survival_fraction,
                  [](double x) { return x > 0.0 && x <= 1.0; }, "is not in (0, 1]")
          .number("mutate_only_fraction", &NeatConfig::mutate_only_fraction, unit_closed, "is not in [0, 1]")
          .number("interspecies_mating", &NeatConfig::interspecies_mating, unit_closed, "is not in [0, 1]")
          .number("disabled_inherit", &NeatConfig::disabled_inherit, unit_closed, "is not in [0, 1]")
          .number("weight_mutation_prob", &NeatConfig::weight_mutation_prob, unit_closed, "is not in [0, 1]")
          .number("weight_gene_rate", &NeatConfig::weight_gene_rate, unit_closed, "is not in [0, 1]")
          .number("weight_perturb_prob", &NeatConfig::weight_perturb_prob, unit_closed, "is not in [0, 1]")
          .number("weight_perturb_power", &NeatConfig::weight_perturb_power, non_negative, "is not >= 0")
          .number("weight_replace_range", &NeatConfig::weight_replace_range, non_negative, "is not >= 0")
          .number("weight_max", &NeatConfig::weight_max, positive, "is not > 0")
          .number("add_node_prob", &NeatConfig::add_node_prob, unit_closed, "is not in [0, 1]")
          .number("add_connection_prob", &NeatConfig::add_connection_prob, unit_closed, "is not in [0, 1]")
          .number("toggle_enable_prob", &NeatConfig::toggle_enable_prob, unit_closed, "is not in [0, 1]")
          .integer("add_connection_attempts", &NeatConfig::add_connection_attempts, 1)
          .integer("max_episode_steps", &NeatConfig::max_episode_steps, 1)
          .integer("checkpoint_every_generations", &NeatConfig::checkpoint_every_generations, 1);
  return fields;
}

}  // namespace

NeatConfig neat_config_from_json(const nlohmann::json& j, NeatConfig base) { return neat_fields().apply(j, base); }

nlohmann::json to_json(const NeatConfig& c) { return neat_fields().to_json(c); }

// ---------------------------------------------------------------------------------------------
// The population: evaluate, speciate, reproduce
// ---------------------------------------------------------------------------------------------

Neat::Neat(const NeatConfig& config, int inputs, int outputs, uint64_t seed)
    : config_(config), inputs_(inputs), outputs_(outputs), rng_(make_rng(seed, 4)), threshold_(config.compat_threshold) {
  if (inputs <= 0 || outputs <= 0) {
    throw ConfigError("neat: inputs " + std::to_string(inputs) + " and outputs " + std::to_string(outputs) + " must be > 0");
  }
  // Every genome starts as the same minimal topology, so the initial genes share innovation numbers.
  const int leading = inputs + (config_.bias_input ? 1 : 0);
  Genome base;
  for (int id = 0; id < inputs; ++id) base.nodes.push_back({id, NeatNodeType::kInput});
  if (config_.bias_input) base.nodes.push_back({inputs, NeatNodeType::kBias});
  for (int o = 0; o < outputs; ++o) base.nodes.push_back({leading + o, NeatNodeType::kOutput});
  int innovation = 0;
  for (int i = 0; i < leading; ++i) {
    for (int o = 0; o < outputs; ++o) base.conns.push_back({i, leading + o, 0.0, true, innovation++});
  }
  tracker_ = InnovationTracker(leading + outputs, innovation);
  population_.assign(static_cast<size_t>(config_.population_size), base);
  for (auto& g : population_) {
    for (auto& c : g.conns) c.weight = uniform_symmetric(rng_, config_.initial_weight_range);
  }
}

NeatNetwork Neat::network(const Genome& genome) const {
  return NeatNetwork(genome, inputs_, outputs_, config_.bias_input, config_.recurrent, config_.sigmoid_slope);
}

GenerationStats Neat::epoch(const Fitness& fitness, WorkerPool& pool) {
  const std::vector<double> scores = pool.map(population_.size(), [&](size_t i) {
    NeatNetwork net = network(population_[i]);
    return fitness(net, i);
  });
  ++generation_;
  evaluations_ += static_cast<int64_t>(population_.size());
  GenerationStats stats;
  stats.generation = generation_;
  stats.threshold = threshold_;
  double sum = 0.0;
  for (size_t i = 0; i < population_.size(); ++i) {
    population_[i].fitness = scores[i];
    sum += scores[i];
    if (scores[i] > scores[stats.best_index]) stats.best_index = i;
  }
  const Genome& champion = population_[stats.best_index];
  stats.best_fitness = champion.fitness;
  stats.mean_fitness = sum / static_cast<double>(population_.size());
  stats.best_hidden = champion.hidden_count();
  stats.best_connections = champion.enabled_count();
  if (!have_best_ || champion.fitness > best_.fitness) {
    best_ = champion;
    have_best_ = true;
  }
  speciate();
  stats.species = static_cast<int>(species_.size());
  stats.evaluations = evaluations_;
  reproduce();
  return stats;
}

void Neat::speciate() {
  for (auto& s : species_) s.members.clear();
  for (size_t i = 0; i < population_.size(); ++i) {
    Genome& g = population_[i];
    bool placed = false;
    for (auto& s : species_) {
      if (compatibility_distance(g, s.representative, config_) < threshold_) {
        s.members.push_back(i);
        g.species = s.id;
        placed = true;
        break;
      }
    }
    if (!placed) {
      g.species = next_species_id_;
      species_.push_back(Species{next_species_id_++, g, -std::numeric_limits<double>::infinity(), generation_, {i}});
    }
  }
  species_.erase(std::remove_if(species_.begin(), species_.end(), [](const Species& s) { return s.members.empty(); }),
                 species_.end());
  if (config_.target_species > 0) {
    const int count = static_cast<int>(species_.size());
    if (count > config_.target_species) threshold_ += config_.threshold_step;
    if (count < config_.target_species) threshold_ = std::max(config_.threshold_min, threshold_ - config_.threshold_step);
  }
}

void Neat::reproduce() {
  tracker_.new_generation();
  // Stagnation: a species whose best has not risen for stagnation_generations goes, except the one
  // holding the generation's best genome.
  size_t best_index = 0;
  for (size_t i = 0; i < population_.size(); ++i) {
    if (population_[i].fitness > population_[best_index].fitness) best_index = i;
  }
  const int best_species = population_[best_index].species;
  for (auto& s : species_) {
    double top = -std::numeric_limits<double>::infinity();
    for (const size_t m : s.members) top = std::max(top, population_[m].fitness);
    if (top > s.best_fitness) {
      s.best_fitness = top;
      s.last_improved = generation_;
    }
  }
  species_.erase(std::remove_if(species_.begin(), species_.end(),
                                [&](const Species& s) {
                                  return s.id != best_species &&
                                         generation_ - s.last_improved >= config_.stagnation_generations;
                                }),
                 species_.end());

  // Explicit fitness sharing: a species' share of offspring is the sum of its members' fitness
  // divided by its size. Fitness is shifted to be >= 0 first (episode returns can be negative).
  double low = 0.0;
  for (const auto& g : population_) low = std::min(low, g.fitness);
  std::vector<double> share(species_.size(), 0.0);
  double total = 0.0;
  for (size_t s = 0; s < species_.size(); ++s) {
    for (const size_t m : species_[s].members) share[s] += population_[m].fitness - low;
    share[s] /= static_cast<double>(species_[s].members.size());
    total += share[s];
  }
  const int pop = config_.population_size;
  std::vector<int> counts(species_.size(), 0);
  std::vector<std::pair<double, size_t>> remainders;
  int assigned = 0;
  for (size_t s = 0; s < species_.size(); ++s) {
    const double exact = total > 0.0 ? share[s] / total * pop : static_cast<double>(pop) / static_cast<double>(species_.size());
    counts[s] = static_cast<int>(std::floor(exact));
    assigned += counts[s];
    remainders.emplace_back(exact - counts[s], s);
  }
  std::stable_sort(remainders.begin(), remainders.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (size_t k = 0; assigned < pop && !remainders.empty(); k = (k + 1) % remainders.size(), ++assigned) {
    ++counts[remainders[k].second];
  }

  std::vector<Genome> next;
  next.reserve(static_cast<size_t>(pop));
  for (size_t s = 0; s < species_.size(); ++s) {
    Species& sp = species_[s];
    std::vector<size_t> ranked = sp.members;
    std::stable_sort(ranked.begin(), ranked.end(),
                     [&](size_t a, size_t b) { return population_[a].fitness > population_[b].fitness; });
    // The paper's representative for the next generation: a random member of this one.
    sp.representative = population_[sp.members[static_cast<size_t>(uniform_index(rng_, static_cast<int64_t>(sp.members.size())))]];
    int left = counts[s];
    if (left > 0 && static_cast<int>(ranked.size()) >= config_.elitism_min_size) {
      next.push_back(population_[ranked.front()]);
      --left;
    }
    const auto parents = static_cast<int64_t>(
        std::max<size_t>(1, static_cast<size_t>(std::ceil(config_.survival_fraction * static_cast<double>(ranked.size())))));
    for (; left > 0; --left) {
      const Genome& mom = population_[ranked[static_cast<size_t>(uniform_index(rng_, parents))]];
      Genome child;
      if (uniform01(rng_) < config_.mutate_only_fraction) {
        child = mom;
      } else {
        const Genome* dad = nullptr;
        if (uniform01(rng_) < config_.interspecies_mating) {
          dad = &population_[static_cast<size_t>(uniform_index(rng_, static_cast<int64_t>(population_.size())))];
        } else {
          dad = &population_[ranked[static_cast<size_t>(uniform_index(rng_, parents))]];
        }
        // Equal fitness: the smaller genome counts as fitter, so ties do not bloat.
        const bool mom_fitter = mom.fitness > dad->fitness ||
                                (mom.fitness == dad->fitness && mom.conns.size() <= dad->conns.size());
        child = mom_fitter ? neat_crossover(mom, *dad, config_, rng_) : neat_crossover(*dad, mom, config_, rng_);
      }
      mutate(child);
      next.push_back(std::move(child));
    }
  }
  for (auto& g : next) {
    g.fitness = 0.0;
    g.species = -1;
  }
  std::vector<Species> kept;  // a species given no offspring has died out
  for (size_t s = 0; s < species_.size(); ++s) {
    if (counts[s] == 0) continue;
    species_[s].members.clear();
    kept.push_back(std::move(species_[s]));
  }
  species_ = std::move(kept);
  population_ = std::move(next);
}

void Neat::mutate(Genome& child) {
  // As in the paper's code, a structural mutation replaces the weight mutation for that child, so
  // the new gene is tried with the weights it came with. Add-node and add-connection are drawn
  // independently: XOR needs a new node to gain its second input soon (median 36 -> 26 generations).
  bool structural = false;
  if (uniform01(rng_) < config_.add_node_prob) structural = neat_add_node(child, tracker_, rng_);
  if (uniform01(rng_) < config_.add_connection_prob) {
    structural = neat_add_connection(child, config_, tracker_, rng_) || structural;
  }
  if (!structural && uniform01(rng_) < config_.weight_mutation_prob) neat_mutate_weights(child, config_, rng_);
  if (!child.conns.empty() && uniform01(rng_) < config_.toggle_enable_prob) {
    NeatConnGene& c = child.conns[static_cast<size_t>(uniform_index(rng_, static_cast<int64_t>(child.conns.size())))];
    // Disabling a gene of a feed-forward net is always safe; re-enabling cannot close a cycle
    // either, since add-connection already checked disabled genes.
    c.enabled = !c.enabled;
  }
}

// ---------------------------------------------------------------------------------------------
// Checkpoints and the policy
// ---------------------------------------------------------------------------------------------

nlohmann::json Neat::checkpoint() const {
  nlohmann::json population = nlohmann::json::array();
  for (const auto& g : population_) population.push_back(to_json(g));
  nlohmann::json species = nlohmann::json::array();
  for (const auto& s : species_) {
    species.push_back({{"id", s.id},
                       {"representative", to_json(s.representative)},
                       {"best_fitness", s.best_fitness},
                       {"last_improved", s.last_improved}});
  }
  return {{"learner", "neat"},
          {"config", to_json(config_)},
          {"inputs", inputs_},
          {"outputs", outputs_},
          {"rng", rng_state(rng_)},
          {"next_node_id", tracker_.next_node_id()},
          {"next_innovation", tracker_.next_innovation()},
          {"population", population},
          {"species", species},
          {"best", have_best_ ? to_json(best_) : nlohmann::json()},
          {"generation", generation_},
          {"next_species_id", next_species_id_},
          {"threshold", threshold_},
          {"evaluations", evaluations_}};
}

void Neat::restore(const nlohmann::json& state) {
  try {
    if (state.at("inputs").get<int>() != inputs_ || state.at("outputs").get<int>() != outputs_) {
      throw ConfigError("neat checkpoint: made for " + state.at("inputs").dump() + " inputs / " +
                        state.at("outputs").dump() + " outputs, this run has " + std::to_string(inputs_) + " / " +
                        std::to_string(outputs_));
    }
    // The checkpoint's config wins: resuming must continue the exact same run.
    config_ = neat_config_from_json(state.at("config"), NeatConfig{});
    rng_restore(rng_, state.at("rng").get<std::string>());
    tracker_ = InnovationTracker(state.at("next_node_id").get<int>(), state.at("next_innovation").get<int>());
    population_.clear();
    for (const auto& g : state.at("population")) population_.push_back(genome_from_json(g));
    species_.clear();
    for (const auto& s : state.at("species")) {
      // -inf does not survive JSON (it becomes null): a species that never scored.
      const auto& bf = s.at("best_fitness");
      species_.push_back(Species{s.at("id").get<int>(), genome_from_json(s.at("representative")),
                                 bf.is_null() ? -std::numeric_limits<double>::infinity() : bf.get<double>(),
                                 s.at("last_improved").get<int>(), {}});
    }
    have_best_ = !state.at("best").is_null();
    if (have_best_) best_ = genome_from_json(state.at("best"));
    generation_ = state.at("generation").get<int>();
    next_species_id_ = state.at("next_species_id").get<int>();
    threshold_ = state.at("threshold").get<double>();
    evaluations_ = state.at("evaluations").get<int64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("neat checkpoint: malformed: ") + e.what());
  }
}

nlohmann::json Neat::policy() const {
  return {{"learner", "neat"},
          {"inputs", inputs_},
          {"outputs", outputs_},
          {"bias", config_.bias_input},
          {"recurrent", config_.recurrent},
          {"slope", config_.sigmoid_slope},
          {"genome", to_json(have_best_ ? best_ : population_.front())}};
}

// ---------------------------------------------------------------------------------------------
// Training on an Env
// ---------------------------------------------------------------------------------------------

StepResult neat_step(NeatNetwork& net, Env& env, const std::vector<float>& obs) {
  const std::vector<double> out = net.activate(std::vector<double>(obs.begin(), obs.end()));
  if (env.spec().action_dim > 0) {
    std::vector<float> action(out.size());
    for (size_t k = 0; k < out.size(); ++k) action[k] = static_cast<float>(2.0 * out[k] - 1.0);
    return env.step(action);
  }
  return env.step(static_cast<int>(std::max_element(out.begin(), out.end()) - out.begin()));
}

void train_neat(const EnvFactory& make_env, const NeatConfig& config, uint64_t seed, TrainContext& ctx, int threads,
                const nlohmann::json* resume_from) {
  const EnvSpec spec = make_env(mix_seed(seed, 5))->spec();
  const bool continuous = spec.action_dim > 0;
  const int outputs = continuous ? spec.action_dim : spec.action_count;
  Neat neat(config, spec.obs_dim, outputs, seed);
  int64_t total_steps = 0;
  int64_t episodes = 0;
  auto state = [&] {
    return nlohmann::json{{"learner", "neat"},
                          {"neat", neat.checkpoint()},
                          {"loop", {{"total_steps", total_steps}, {"episodes", episodes}}}};
  };
  if (resume_from != nullptr) {
    try {
      neat.restore(resume_from->at("neat"));
      total_steps = resume_from->at("loop").at("total_steps").get<int64_t>();
      episodes = resume_from->at("loop").at("episodes").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint: malformed training state: ") + e.what());
    }
  }

  WorkerPool pool(threads);
  train_then_save([&] {
    while (!ctx.should_stop(total_steps, episodes, neat.generation())) {
      // Every genome of a generation meets the same terrain, each on its own Env built from that seed,
      // so the scores do not depend on which thread ran which genome.
      const uint64_t env_seed = mix_seed(seed, 1000 + static_cast<uint64_t>(neat.generation()));
      const size_t pop = neat.population().size();
      std::vector<int64_t> steps(pop, 0);
      std::vector<int64_t> falls(pop, 0);
      const int max_steps = neat.config().max_episode_steps;
      const GenerationStats g = neat.epoch(
          [&](NeatNetwork& net, size_t i) {
            std::unique_ptr<Env> env = make_env(env_seed);
            std::vector<float> obs = env->reset();
            double episode_return = 0.0;
            for (int t = 0; t < max_steps; ++t) {
              StepResult r = neat_step(net, *env, obs);
              ++steps[i];
              if (r.fell) ++falls[i];
              episode_return += r.reward;
              obs = std::move(r.obs);
              if (r.terminated || r.truncated) break;
            }
            return episode_return;
          },
          pool);
      int64_t generation_steps = 0;
      int64_t generation_falls = 0;
      for (size_t i = 0; i < pop; ++i) {
        generation_steps += steps[i];
        generation_falls += falls[i];
      }
      total_steps += generation_steps;
      episodes += static_cast<int64_t>(pop);
      EpisodeStats es;
      es.episode = g.generation - 1;
      es.episode_return = g.best_fitness;
      es.steps = generation_steps;
      es.total_steps = total_steps;
      es.total_episodes = episodes;
      es.generations = g.generation;
      es.falls = generation_falls;
      es.rollouts = static_cast<int64_t>(pop);
      es.extra = {{"generation", g.generation},     {"best", g.best_fitness},
                  {"mean", g.mean_fitness},         {"species", g.species},
                  {"best_hidden", g.best_hidden},   {"best_connections", g.best_connections},
                  {"threshold", g.threshold},       {"evaluations", g.evaluations}};
      ctx.on_episode(es);
      if (g.generation % neat.config().checkpoint_every_generations == 0) ctx.save(state(), neat.policy());
    }
  }, [&] { ctx.save(state(), neat.policy()); });
}

}  // namespace gaitlab::host
