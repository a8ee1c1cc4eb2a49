// NEAT's genomes and the networks they encode: genes and their JSON, the compatibility distance,
// innovation numbers, crossover and the mutations, and activation. The population and the training
// loop that use them are neat.cpp.
#include "host/learn/neat.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

// ---------------------------------------------------------------------------------------------
// Genomes and their operators
// ---------------------------------------------------------------------------------------------

int Genome::hidden_count() const {
  return static_cast<int>(std::count_if(nodes.begin(), nodes.end(),
                                        [](const NeatNodeGene& n) { return n.type == NeatNodeType::kHidden; }));
}

int Genome::enabled_count() const {
  return static_cast<int>(std::count_if(conns.begin(), conns.end(), [](const NeatConnGene& c) { return c.enabled; }));
}

nlohmann::json to_json(const Genome& g) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const auto& n : g.nodes) nodes.push_back({n.id, static_cast<int>(n.type)});
  nlohmann::json conns = nlohmann::json::array();
  for (const auto& c : g.conns) conns.push_back({c.in, c.out, c.weight, c.enabled, c.innovation});
  return {{"nodes", nodes}, {"conns", conns}, {"fitness", g.fitness}, {"species", g.species}};
}

Genome genome_from_json(const nlohmann::json& j) {
  try {
    Genome g;
    for (const auto& n : j.at("nodes")) {
      const int type = n.at(1).get<int>();
      if (type < 0 || type > 3) throw ConfigError("neat genome: node type " + std::to_string(type) + " is not 0..3");
      g.nodes.push_back({n.at(0).get<int>(), static_cast<NeatNodeType>(type)});
    }
    for (const auto& c : j.at("conns")) {
      g.conns.push_back({c.at(0).get<int>(), c.at(1).get<int>(), c.at(2).get<double>(), c.at(3).get<bool>(),
                         c.at(4).get<int>()});
    }
    g.fitness = j.at("fitness").get<double>();
    g.species = j.at("species").get<int>();
    return g;
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("neat genome: malformed: ") + e.what());
  }
}

double compatibility_distance(const Genome& a, const Genome& b, const NeatConfig& config) {
  size_t i = 0;
  size_t j = 0;
  int disjoint = 0;
  int matching = 0;
  double weight_diff = 0.0;
  while (i < a.conns.size() && j < b.conns.size()) {
    const int ia = a.conns[i].innovation;
    const int ib = b.conns[j].innovation;
    if (ia == ib) {
      weight_diff += std::abs(a.conns[i].weight - b.conns[j].weight);
      ++matching;
      ++i;
      ++j;
    } else if (ia < ib) {
      ++disjoint;
      ++i;
    } else {
      ++disjoint;
      ++j;
    }
  }
  // Whatever is left lies beyond the other genome's last innovation.
  const int excess = static_cast<int>((a.conns.size() - i) + (b.conns.size() - j));
  const size_t larger = std::max(a.conns.size(), b.conns.size());
  const double n = larger < static_cast<size_t>(config.normalize_min_genes) ? 1.0 : static_cast<double>(larger);
  const double w = matching > 0 ? weight_diff / matching : 0.0;
  return config.c1_excess * excess / n + config.c2_disjoint * disjoint / n + config.c3_weight * w;
}

int InnovationTracker::connection(int in, int out) {
  const auto key = std::make_pair(in, out);
  const auto it = connections_.find(key);
  if (it != connections_.end()) return it->second;
  const int innovation = next_innovation_++;
  connections_[key] = innovation;
  return innovation;
}

InnovationTracker::Split InnovationTracker::split(int innovation) {
  const auto it = splits_.find(innovation);
  if (it != splits_.end()) return it->second;
  const Split s{next_node_id_++, next_innovation_++, next_innovation_++};
  splits_[innovation] = s;
  return s;
}

void InnovationTracker::new_generation() {
  connections_.clear();
  splits_.clear();
}

namespace {

void sort_genes(Genome& g) {
  std::sort(g.nodes.begin(), g.nodes.end(), [](const auto& x, const auto& y) { return x.id < y.id; });
  std::sort(g.conns.begin(), g.conns.end(), [](const auto& x, const auto& y) { return x.innovation < y.innovation; });
}

bool has_node(const Genome& g, int id) {
  return std::any_of(g.nodes.begin(), g.nodes.end(), [id](const NeatNodeGene& n) { return n.id == id; });
}

// Would in->out close a cycle? It does if out already reaches in (disabled genes count: they may be
// re-enabled later).
bool creates_cycle(const Genome& g, int in, int out) {
  if (in == out) return true;
  std::vector<int> stack{out};
  std::set<int> seen{out};
  while (!stack.empty()) {
    const int node = stack.back();
    stack.pop_back();
    for (const auto& c : g.conns) {
      if (c.in != node) continue;
      if (c.out == in) return true;
      if (seen.insert(c.out).second) stack.push_back(c.out);
    }
  }
  return false;
}

}  // namespace

Genome neat_crossover(const Genome& fitter, const Genome& other, const NeatConfig& config, Rng& rng) {
  Genome child;
  child.nodes = fitter.nodes;  // matching genes join the same nodes; the rest comes from `fitter`
  size_t j = 0;
  for (const auto& gene : fitter.conns) {
    while (j < other.conns.size() && other.conns[j].innovation < gene.innovation) ++j;
    if (j < other.conns.size() && other.conns[j].innovation == gene.innovation) {
      const NeatConnGene& mate = other.conns[j];
      NeatConnGene inherited = uniform01(rng) < 0.5 ? gene : mate;
      if (!gene.enabled || !mate.enabled) inherited.enabled = !(uniform01(rng) < config.disabled_inherit);
      child.conns.push_back(inherited);
    } else {
      child.conns.push_back(gene);  // disjoint or excess: the fitter parent's
    }
  }
  return child;
}

bool neat_add_node(Genome& genome, InnovationTracker& tracker, Rng& rng) {
  // As in Stanley's own code, a link from the bias is never split: the new node would only ever see
  // a constant.
  std::set<int> bias;
  for (const auto& n : genome.nodes) {
    if (n.type == NeatNodeType::kBias) bias.insert(n.id);
  }
  std::vector<size_t> enabled;
  for (size_t i = 0; i < genome.conns.size(); ++i) {
    if (genome.conns[i].enabled && bias.count(genome.conns[i].in) == 0) enabled.push_back(i);
  }
  if (enabled.empty()) return false;
  NeatConnGene& old = genome.conns[enabled[static_cast<size_t>(uniform_index(rng, static_cast<int64_t>(enabled.size())))]];
  old.enabled = false;
  const int in = old.in;
  const int out = old.out;
  const double weight = old.weight;
  InnovationTracker::Split s = tracker.split(old.innovation);
  if (has_node(genome, s.node_id)) {
    // This genome split the same connection earlier in the generation (it was re-enabled since):
    // a second, distinct node.
    s.node_id = tracker.fresh_node();
    s.in_innovation = tracker.connection(in, s.node_id);
    s.out_innovation = tracker.connection(s.node_id, out);
  }
  genome.nodes.push_back({s.node_id, NeatNodeType::kHidden});
  genome.conns.push_back({in, s.node_id, 1.0, true, s.in_innovation});
  genome.conns.push_back({s.node_id, out, weight, true, s.out_innovation});
  sort_genes(genome);
  return true;
}

bool neat_add_connection(Genome& genome, const NeatConfig& config, InnovationTracker& tracker, Rng& rng) {
  const auto count = static_cast<int64_t>(genome.nodes.size());
  for (int attempt = 0; attempt < config.add_connection_attempts; ++attempt) {
    const NeatNodeGene& from = genome.nodes[static_cast<size_t>(uniform_index(rng, count))];
    const NeatNodeGene& to = genome.nodes[static_cast<size_t>(uniform_index(rng, count))];
    if (to.type == NeatNodeType::kInput || to.type == NeatNodeType::kBias) continue;
    const bool exists = std::any_of(genome.conns.begin(), genome.conns.end(),
                                    [&](const NeatConnGene& c) { return c.in == from.id && c.out == to.id; });
    if (exists) continue;
    if (!config.recurrent && creates_cycle(genome, from.id, to.id)) continue;
    const int in = from.id;
    const int out = to.id;
    genome.conns.push_back({in, out, uniform_symmetric(rng, config.initial_weight_range), true, tracker.connection(in, out)});
    sort_genes(genome);
    return true;
  }
  return false;
}

void neat_mutate_weights(Genome& genome, const NeatConfig& config, Rng& rng) {
  for (auto& c : genome.conns) {
    if (uniform01(rng) >= config.weight_gene_rate) continue;
    if (uniform01(rng) < config.weight_perturb_prob) {
      c.weight += standard_normal(rng) * config.weight_perturb_power;
    } else {
      c.weight = uniform_symmetric(rng, config.weight_replace_range);
    }
    c.weight = std::clamp(c.weight, -config.weight_max, config.weight_max);
  }
}

// ---------------------------------------------------------------------------------------------
// The network
// ---------------------------------------------------------------------------------------------

NeatNetwork::NeatNetwork(const Genome& genome, int inputs, int outputs, bool bias, bool recurrent, double slope)
    : inputs_(inputs), outputs_(outputs), bias_(bias), recurrent_(recurrent), slope_(slope) {
  std::map<int, int> index;  // node id -> compact index; inputs and bias first, by id
  for (const auto& n : genome.nodes) index.emplace(n.id, static_cast<int>(index.size()));
  const int leading = inputs + (bias ? 1 : 0);
  for (int id = 0; id < leading; ++id) {
    const auto it = index.find(id);
    if (it == index.end() || it->second != id) throw ConfigError("neat network: inputs must be nodes 0.." + std::to_string(leading - 1));
  }
  const int n = static_cast<int>(index.size());
  in_.assign(static_cast<size_t>(n), {});
  for (const auto& c : genome.conns) {
    if (!c.enabled) continue;
    const auto from = index.find(c.in);
    const auto to = index.find(c.out);
    if (from == index.end() || to == index.end()) throw ConfigError("neat network: connection to a missing node");
    if (to->second < leading) throw ConfigError("neat network: connection into an input");
    in_[static_cast<size_t>(to->second)].push_back({to->second, from->second, c.weight});
  }
  for (const auto& node : genome.nodes) {
    if (node.type == NeatNodeType::kOutput) output_index_.push_back(index.at(node.id));
  }
  if (static_cast<int>(output_index_.size()) != outputs) throw ConfigError("neat network: genome has the wrong number of outputs");
  if (!recurrent) {
    // Kahn's algorithm over the non-input nodes.
    std::vector<int> pending(static_cast<size_t>(n), 0);
    std::vector<std::vector<int>> fanout(static_cast<size_t>(n));
    for (int k = leading; k < n; ++k) {
      for (const auto& e : in_[static_cast<size_t>(k)]) {
        if (e.from >= leading) {
          ++pending[static_cast<size_t>(k)];
          fanout[static_cast<size_t>(e.from)].push_back(k);
        }
      }
    }
    std::vector<int> ready;
    for (int k = n - 1; k >= leading; --k) {
      if (pending[static_cast<size_t>(k)] == 0) ready.push_back(k);
    }
    while (!ready.empty()) {
      const int k = ready.back();
      ready.pop_back();
      order_.push_back(k);
      for (const int next : fanout[static_cast<size_t>(k)]) {
        if (--pending[static_cast<size_t>(next)] == 0) ready.push_back(next);
      }
    }
    if (static_cast<int>(order_.size()) != n - leading) throw ConfigError("neat network: a feed-forward genome has a cycle");
  }
  values_.assign(static_cast<size_t>(n), 0.0);
  next_ = values_;
}

void NeatNetwork::reset() {
  std::fill(values_.begin(), values_.end(), 0.0);
  std::fill(next_.begin(), next_.end(), 0.0);
}

std::vector<double> NeatNetwork::activate(const std::vector<double>& inputs) {
  if (static_cast<int>(inputs.size()) != inputs_) {
    throw ConfigError("neat network: " + std::to_string(inputs.size()) + " inputs, expected " + std::to_string(inputs_));
  }
  const int leading = inputs_ + (bias_ ? 1 : 0);
  for (int i = 0; i < inputs_; ++i) values_[static_cast<size_t>(i)] = inputs[static_cast<size_t>(i)];
  if (bias_) values_[static_cast<size_t>(inputs_)] = 1.0;
  auto sigmoid = [this](double x) { return 1.0 / (1.0 + std::exp(-slope_ * x)); };
  if (recurrent_) {
    for (size_t k = 0; k < values_.size(); ++k) {
      if (static_cast<int>(k) < leading) {
        next_[k] = values_[k];
        continue;
      }
      double sum = 0.0;
      for (const auto& e : in_[k]) sum += e.weight * values_[static_cast<size_t>(e.from)];
      next_[k] = sigmoid(sum);
    }
    std::swap(values_, next_);
  } else {
    for (const int k : order_) {
      double sum = 0.0;
      for (const auto& e : in_[static_cast<size_t>(k)]) sum += e.weight * values_[static_cast<size_t>(e.from)];
      values_[static_cast<size_t>(k)] = sigmoid(sum);
    }
  }
  std::vector<double> out;
  out.reserve(output_index_.size());
  for (const int k : output_index_) out.push_back(values_[static_cast<size_t>(k)]);
  return out;
}

NeatNetwork NeatNetwork::from_policy(const nlohmann::json& p) {
  try {
    if (p.at("learner").get<std::string>() != "neat") throw ConfigError("neat policy: not a NEAT policy");
    return NeatNetwork(genome_from_json(p.at("genome")), p.at("inputs").get<int>(), p.at("outputs").get<int>(),
                       p.at("bias").get<bool>(), p.at("recurrent").get<bool>(), p.at("slope").get<double>());
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("neat policy: malformed: ") + e.what());
  }
}

}  // namespace gaitlab::host
