#pragma once
// Reading one section of a JSON configuration into a struct, key by key, so that every section
// (a task's, a learner's) rejects the same mistakes with the same kind of message: an unknown key, a
// value of the wrong type, a value out of range — each naming "<section>.<key>" and the value.
#include <cmath>
#include <functional>
#include <limits>
#include <map>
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

  explicit ConfigFields(std::string section) : section_(std::move(section)) {}

  // A real number; `ok` decides the range and `rule` says it in the error ("is not > 0").
  ConfigFields& number(const std::string& key, double Config::*field, std::function<bool(double)> ok,
                       const std::string& rule) {
    return custom(key, [section = section_, key, field, ok, rule](Config& c, const nlohmann::json& v) {
      const double x = config_number(section, key, v);
      if (!ok(x)) config_bad_value(section, key, v, rule);
      c.*field = x;
    });
  }

  // A whole number in [min_value, max_value]; 1e5 is accepted as the integer it is.
  ConfigFields& integer(const std::string& key, int Config::*field, int min_value,
                        int max_value = std::numeric_limits<int>::max()) {
    return custom(key, [section = section_, key, field, min_value, max_value](Config& c, const nlohmann::json& v) {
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
    return custom(key, [section = section_, key, field](Config& c, const nlohmann::json& v) {
      if (!v.is_boolean()) config_bad_value(section, key, v, "is not true or false");
      c.*field = v.get<bool>();
    });
  }

  // One of a fixed set of strings.
  ConfigFields& choice(const std::string& key, std::string Config::*field, std::vector<std::string> allowed) {
    return custom(key, [section = section_, key, field, allowed](Config& c, const nlohmann::json& v) {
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
    return custom(key, [section = section_, key, field](Config& c, const nlohmann::json& v) {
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

  ConfigFields& custom(const std::string& key, Setter setter) {
    setters_[key] = std::move(setter);
    return *this;
  }

  // Overrides `base` with every key of `j`. Throws ConfigError for a non-object, an unknown key
  // (listing the known ones) or a bad value.
  Config apply(const nlohmann::json& j, Config base) const {
    if (!j.is_object()) throw ConfigError(section_ + ": " + excerpt(j.dump()) + " is not an object of settings");
    for (const auto& [key, value] : j.items()) {
      const auto it = setters_.find(key);
      if (it == setters_.end()) {
        std::string known;
        for (const auto& [name, setter] : setters_) known += (known.empty() ? "" : ", ") + name;
        throw ConfigError(section_ + "." + excerpt(key) + ": unknown key (value " + excerpt(value.dump()) +
                          "); known keys: " + known);
      }
      it->second(base, value);
    }
    return base;
  }

  const std::string& section() const { return section_; }

 private:
  std::string section_;
  std::map<std::string, Setter> setters_;
};

}  // namespace gaitlab::host
