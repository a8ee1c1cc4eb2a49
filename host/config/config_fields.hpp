#pragma once
// One table per configuration section (a task's, a learner's) that both reads the section into its
// struct, key by key, and writes the struct back out, so a field is named once. Reading rejects the
// same mistakes in every section with the same kind of message: an unknown key, a value of the wrong
// type, a value out of range — each naming "<section>.<key>" and the value.
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

[[noreturn]] inline void config_bad_value(const std::string& section, const std::string& key,
                                          const nlohmann::json& value, const std::string& why) {
  throw ConfigError(section + "." + key + ": " + excerpt(value.dump()) + " " + why);
}

// Sane maxima for sizes that become allocations: a typo like 1e9 must be a message naming the key,
// not std::bad_alloc (or a machine swapping) minutes into a run.
namespace config_limit {
constexpr int kMaxLayerWidth = 4096;
constexpr int kMaxLayers = 16;
constexpr int kMaxBufferSize = 10'000'000;  // replay transitions; 10x the largest preset's
constexpr int kMaxBatchSize = 65'536;
constexpr int kMaxPopulation = 100'000;     // NEAT genomes, ARS directions
constexpr int kMaxRewardWindow = 10'000'000;
}  // namespace config_limit

inline double config_number(const std::string& section, const std::string& key, const nlohmann::json& v) {
  if (!v.is_number()) config_bad_value(section, key, v, "is not a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) config_bad_value(section, key, v, "is not finite");
  return x;
}

// 1e5 parses as a float: accept it when it is a whole number.
inline int config_integer(const std::string& section, const std::string& key, const nlohmann::json& v) {
  if (!v.is_number()) config_bad_value(section, key, v, "is not an integer");
  const double x = v.get<double>();
  if (x != std::floor(x) || std::abs(x) > 2147483647.0) config_bad_value(section, key, v, "is not an integer");
  return static_cast<int>(x);
}

// Ranges for ConfigFields::number, named once so every section means the same by them.
namespace config_range {
inline bool any(double) { return true; }
inline bool positive(double x) { return x > 0.0; }
inline bool non_negative(double x) { return x >= 0.0; }
inline bool unit_closed(double x) { return x >= 0.0 && x <= 1.0; }      // [0, 1]
inline bool unit_open_right(double x) { return x >= 0.0 && x < 1.0; }   // [0, 1)
inline bool unit_open_left(double x) { return x > 0.0 && x <= 1.0; }    // (0, 1]
}  // namespace config_range

// Setters capture the section by value, never `this`, so a table may be copied or moved freely.
template <typename Config>
class ConfigFields {
 public:
  using Setter = std::function<void(Config&, const nlohmann::json&)>;
  using Getter = std::function<nlohmann::json(const Config&)>;

  explicit ConfigFields(std::string section) : section_(std::move(section)) {}

  // A real number; `ok` decides the range and `rule` says it in the error ("is not > 0").
  ConfigFields& number(const std::string& key, double Config::*field, std::function<bool(double)> ok,
                       const std::string& rule) {
    return custom(key, field, [section = section_, key, field, ok, rule](Config& c, const nlohmann::json& v) {
      const double x = config_number(section, key, v);
      if (!ok(x)) config_bad_value(section, key, v, rule);
      c.*field = x;
    });
  }

  // A whole number in [min_value, max_value]; 1e5 is accepted as the integer it is.
  ConfigFields& integer(const std::string& key, int Config::*field, int min_value,
                        int max_value = std::numeric_limits<int>::max()) {
    return custom(key, field, [section = section_, key, field, min_value, max_value](Config& c, const nlohmann::json& v) {
      const int x = config_integer(section, key, v);
      if (x < min_value || x > max_value) {
        config_bad_value(section, key, v,
                         max_value == std::numeric_limits<int>::max()
                             ? "is not >= " + std::to_string(min_value)
                             : "is not in " + std::to_string(min_value) + ".." + std::to_string(max_value));
      }
      c.*field = x;
    });
  }

  ConfigFields& boolean(const std::string& key, bool Config::*field) {
    return custom(key, field, [section = section_, key, field](Config& c, const nlohmann::json& v) {
      if (!v.is_boolean()) config_bad_value(section, key, v, "is not true or false");
      c.*field = v.get<bool>();
    });
  }

  // One of a fixed set of strings.
  ConfigFields& choice(const std::string& key, std::string Config::*field, std::vector<std::string> allowed) {
    return custom(key, field, [section = section_, key, field, allowed](Config& c, const nlohmann::json& v) {
      bool ok = false;
      for (const auto& a : allowed) ok = ok || (v.is_string() && v.get<std::string>() == a);
      if (!ok) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
        config_bad_value(section, key, v, "is not one of " + list);
      }
      c.*field = v.get<std::string>();
    });
  }

  // A non-empty array of positive layer widths, e.g. [24, 18, 14]: at most kMaxLayers of them, each
  // at most kMaxLayerWidth.
  ConfigFields& layer_widths(const std::string& key, std::vector<int> Config::*field) {
    return custom(key, field, [section = section_, key, field](Config& c, const nlohmann::json& v) {
      if (!v.is_array() || v.empty()) config_bad_value(section, key, v, "is not a non-empty array of layer widths");
      if (v.size() > static_cast<size_t>(config_limit::kMaxLayers)) {
        config_bad_value(section, key, v, "has more than " + std::to_string(config_limit::kMaxLayers) + " layers");
      }
      std::vector<int> widths;
      for (const auto& w : v) {
        const int x = config_integer(section, key, w);
        if (x <= 0 || x > config_limit::kMaxLayerWidth) {
          config_bad_value(section, key, v,
                           "has a width that is not in 1.." + std::to_string(config_limit::kMaxLayerWidth));
        }
        widths.push_back(x);
      }
      c.*field = widths;
    });
  }

  // A field whose JSON is the member's own (nlohmann's conversion), read by `setter`.
  template <typename T>
  ConfigFields& custom(const std::string& key, T Config::*field, Setter setter) {
    return custom(key, std::move(setter), [field](const Config& c) { return nlohmann::json(c.*field); });
  }

  ConfigFields& custom(const std::string& key, Setter setter, Getter getter) {
    // A key named twice would have its first field silently never read nor written.
    if (!fields_.emplace(key, Field{std::move(setter), std::move(getter)}).second) {
      throw std::logic_error(section_ + "." + key + ": declared twice in the config table");
    }
    return *this;
  }

  // Overrides `base` with every key of `j`. Throws ConfigError for a non-object, an unknown key
  // (listing the known ones) or a bad value.
  Config apply(const nlohmann::json& j, Config base) const {
    if (!j.is_object()) throw ConfigError(section_ + ": " + excerpt(j.dump()) + " is not an object of settings");
    for (const auto& [key, value] : j.items()) {
      const auto it = fields_.find(key);
      if (it == fields_.end()) {
        std::string known;
        for (const auto& [name, field] : fields_) known += (known.empty() ? "" : ", ") + name;
        throw ConfigError(section_ + "." + excerpt(key) + ": unknown key (value " + excerpt(value.dump()) +
                          "); known keys: " + known);
      }
      it->second.set(base, value);
    }
    return base;
  }

  // Every key of the table with its value in `c`: what apply() reads back into the same struct, and
  // what config.json and checkpoints hold.
  nlohmann::json to_json(const Config& c) const {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [key, field] : fields_) j[key] = field.get(c);
    return j;
  }

  std::vector<std::string> keys() const {
    std::vector<std::string> names;
    for (const auto& [key, field] : fields_) names.push_back(key);
    return names;
  }

  const std::string& section() const { return section_; }

 private:
  struct Field {
    Setter set;
    Getter get;
  };
  std::string section_;
  std::map<std::string, Field> fields_;
};

}  // namespace gaitlab::host
