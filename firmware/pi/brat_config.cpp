#include "firmware/pi/brat_config.hpp"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace gaitlab::pi {
namespace {

using nlohmann::json;

// Kept identical to firmware/pi/brat.json (a test compares the two).
const char* const kDefaultJson = R"({
  "ssc32": { "port": "/dev/ttyAMA0", "baud": 115200 },
  "i2c":   { "device": "/dev/i2c-1", "address": 104 },
  "joints": [
    { "name": "l_hip",   "channel": 16, "offset_us": 0, "direction":  1, "min_us": 900, "max_us": 2100 },
    { "name": "l_knee",  "channel": 17, "offset_us": 0, "direction":  1, "min_us": 900, "max_us": 2100 },
    { "name": "l_ankle", "channel": 18, "offset_us": 0, "direction":  1, "min_us": 900, "max_us": 2100 },
    { "name": "r_hip",   "channel": 2,  "offset_us": 0, "direction": -1, "min_us": 900, "max_us": 2100 },
    { "name": "r_knee",  "channel": 1,  "offset_us": 0, "direction": -1, "min_us": 900, "max_us": 2100 },
    { "name": "r_ankle", "channel": 0,  "offset_us": 0, "direction": -1, "min_us": 900, "max_us": 2100 }
  ]
}
)";

// The largest trim that still leaves a servo its full logical range inside 500..2500.
constexpr int kMaxOffsetUs = 500;

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw ConfigError(key + ": " + what);
}

const json& member(const json& obj, const std::string& path, const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end()) fail(path + key, "missing");
  return *it;
}

void reject_unknown_keys(const json& obj, const std::string& path,
                         std::initializer_list<const char*> known) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const bool ok = std::any_of(known.begin(), known.end(),
                                [&](const char* k) { return it.key() == k; });
    if (!ok) fail(path + it.key(), "unknown key (value " + it.value().dump() + ")");
  }
}

const json& object_at(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (!v.is_object()) fail(path + key, v.dump() + " is not an object");
  return v;
}

int int_in(const json& obj, const std::string& path, const char* key, int lo, int hi) {
  const json& v = member(obj, path, key);
  if (!v.is_number_integer()) fail(path + key, v.dump() + " is not an integer");
  const long long x = v.get<long long>();
  if (x < lo || x > hi) {
    fail(path + key, v.dump() + " is not in " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return static_cast<int>(x);
}

std::string string_at(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (!v.is_string() || v.get<std::string>().empty()) {
    fail(path + key, v.dump() + " is not a non-empty string");
  }
  return v.get<std::string>();
}

JointConfig parse_joint(const json& j, const std::string& path) {
  if (!j.is_object()) fail(path.substr(0, path.size() - 1), j.dump() + " is not an object");
  reject_unknown_keys(j, path, {"name", "channel", "offset_us", "direction", "min_us", "max_us"});
  JointConfig joint;
  joint.name = string_at(j, path, "name");
  joint.channel = int_in(j, path, "channel", 0, kMaxChannel);
  joint.offset_us = int_in(j, path, "offset_us", -kMaxOffsetUs, kMaxOffsetUs);
  const json& dir = member(j, path, "direction");
  if (!dir.is_number_integer() || (dir.get<long long>() != 1 && dir.get<long long>() != -1)) {
    fail(path + "direction", dir.dump() + " is not 1 or -1");
  }
  joint.direction = dir.get<int>();
  joint.min_us = int_in(j, path, "min_us", kMinPulseUs, kMaxPulseUs);
  joint.max_us = int_in(j, path, "max_us", kMinPulseUs, kMaxPulseUs);
  return joint;
}

}  // namespace

bool operator==(const Ssc32Config& a, const Ssc32Config& b) {
  return a.port == b.port && a.baud == b.baud && a.reply_timeout_ms == b.reply_timeout_ms;
}
bool operator==(const I2cConfig& a, const I2cConfig& b) {
  return a.device == b.device && a.address == b.address;
}
bool operator==(const BratConfig& a, const BratConfig& b) {
  return a.ssc32 == b.ssc32 && a.i2c == b.i2c && a.joints == b.joints;
}

const std::string& default_brat_config_json() {
  static const std::string text = kDefaultJson;
  return text;
}

BratConfig default_brat_config() { return parse_brat_config(default_brat_config_json()); }

bool is_supported_ssc32_baud(int baud) { return baud == 9600 || baud == 38400 || baud == 115200; }

void validate_brat_config(const BratConfig& c) {
  if (c.ssc32.port.empty()) fail("ssc32.port", "\"\" is not a non-empty string");
  if (!is_supported_ssc32_baud(c.ssc32.baud)) {
    fail("ssc32.baud", std::to_string(c.ssc32.baud) + std::string(" is not one of ") + kSsc32Bauds);
  }
  if (c.ssc32.reply_timeout_ms < kMinReplyTimeoutMs || c.ssc32.reply_timeout_ms > kMaxReplyTimeoutMs) {
    fail("ssc32.reply_timeout_ms", std::to_string(c.ssc32.reply_timeout_ms) + " is not in " +
                                       std::to_string(kMinReplyTimeoutMs) + ".." + std::to_string(kMaxReplyTimeoutMs));
  }
  if (c.i2c.device.empty()) fail("i2c.device", "\"\" is not a non-empty string");
  if (c.i2c.address < 0 || c.i2c.address > 127) {
    fail("i2c.address", std::to_string(c.i2c.address) + " is not in 0..127");
  }
  if (static_cast<int>(c.joints.size()) != kBratJointCount) {
    fail("joints", std::to_string(c.joints.size()) + " joints, the BRAT has " +
                       std::to_string(kBratJointCount));
  }
  std::set<int> channels;
  std::set<std::string> names;
  for (size_t i = 0; i < c.joints.size(); ++i) {
    const JointConfig& j = c.joints[i];
    const std::string path = "joints[" + std::to_string(i) + "].";
    if (j.channel < 0 || j.channel > kMaxChannel) {
      fail(path + "channel", std::to_string(j.channel) + " is not in 0.." + std::to_string(kMaxChannel));
    }
    if (!channels.insert(j.channel).second) {
      fail(path + "channel", std::to_string(j.channel) + " is already used by another joint");
    }
    if (!names.insert(j.name).second) fail(path + "name", "\"" + j.name + "\" is already used");
    if (j.min_us >= j.max_us) {
      fail(path + "min_us", std::to_string(j.min_us) + " is not below max_us " + std::to_string(j.max_us));
    }
    if (j.min_us > kNeutralUs || j.max_us < kNeutralUs) {
      fail(path + "min_us", std::to_string(j.min_us) + ".." + std::to_string(j.max_us) +
                                " does not contain the neutral 1500");
    }
  }
}

BratConfig parse_brat_config(const std::string& json_text) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw ConfigError(std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) fail("(top level)", root.dump() + " is not an object");
  reject_unknown_keys(root, "", {"ssc32", "i2c", "joints"});

  BratConfig c;
  const json& ssc = object_at(root, "", "ssc32");
  reject_unknown_keys(ssc, "ssc32.", {"port", "baud", "reply_timeout_ms"});
  c.ssc32.port = string_at(ssc, "ssc32.", "port");
  const json& baud = member(ssc, "ssc32.", "baud");
  if (!baud.is_number_integer() || !is_supported_ssc32_baud(baud.get<int>())) {
    fail("ssc32.baud", baud.dump() + std::string(" is not one of ") + kSsc32Bauds);
  }
  c.ssc32.baud = baud.get<int>();
  if (ssc.contains("reply_timeout_ms")) {
    c.ssc32.reply_timeout_ms = int_in(ssc, "ssc32.", "reply_timeout_ms", kMinReplyTimeoutMs, kMaxReplyTimeoutMs);
  }

  const json& i2c = object_at(root, "", "i2c");
  reject_unknown_keys(i2c, "i2c.", {"device", "address"});
  c.i2c.device = string_at(i2c, "i2c.", "device");
  c.i2c.address = int_in(i2c, "i2c.", "address", 0, 127);

  const json& joints = member(root, "", "joints");
  if (!joints.is_array()) fail("joints", joints.dump() + " is not an array");
  for (size_t i = 0; i < joints.size(); ++i) {
    c.joints.push_back(parse_joint(joints[i], "joints[" + std::to_string(i) + "]."));
  }
  validate_brat_config(c);
  return c;
}

BratConfig load_brat_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot read config file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_brat_config(text.str());
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

int logical_to_pulse(const JointConfig& joint, int logical_us) {
  const int pulse = kNeutralUs + joint.direction * (logical_us - kNeutralUs) + joint.offset_us;
  return std::clamp(pulse, kMinPulseUs, kMaxPulseUs);
}

int pulse_to_logical(const JointConfig& joint, int pulse_us) {
  return kNeutralUs + joint.direction * (pulse_us - joint.offset_us - kNeutralUs);
}

}  // namespace gaitlab::pi
