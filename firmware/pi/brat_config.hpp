#pragma once
// The BRAT's wiring as configuration (docs/brat.md, "Wiring: the channel map"): which SSC-32 channel
// drives which joint, its mirror direction and trim, the logical soft limits, and where the serial
// controller and the MPU6050 are. Parsing throws ConfigError naming the key and the value.
#include <stdexcept>
#include <string>
#include <vector>

namespace gaitlab::pi {

// Protocol joint order: 0 L hip, 1 L knee, 2 L ankle, 3 R hip, 4 R knee, 5 R ankle.
constexpr int kBratJointCount = 6;
constexpr int kNeutralUs = 1500;
// The SSC-32 clamps every pulse to this range (Lynxmotion SSC-32 manual).
constexpr int kMinPulseUs = 500;
constexpr int kMaxPulseUs = 2500;
constexpr int kMaxChannel = 31;

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Ssc32Config {
  std::string port = "/dev/ttyAMA0";
  int baud = 115200;
  // How long brat-node waits for an answer before it calls the controller silent. A real SSC-32
  // answers within a few ms even at 9600 baud; an emulated one on a loaded machine needs longer.
  int reply_timeout_ms = 50;
};
constexpr int kMinReplyTimeoutMs = 10;
constexpr int kMaxReplyTimeoutMs = 5000;

struct I2cConfig {
  std::string device = "/dev/i2c-1";  // "/dev/i2c-N" or "unix:PATH"
  int address = 0x68;                 // 7-bit
};

struct JointConfig {
  std::string name;
  int channel = 0;
  int offset_us = 0;  // trim added to the channel pulse
  int direction = 1;  // -1 for a mirrored servo
  int min_us = 900;   // logical soft limits
  int max_us = 2100;
  bool operator==(const JointConfig&) const = default;
};

struct BratConfig {
  Ssc32Config ssc32;
  I2cConfig i2c;
  std::vector<JointConfig> joints;
};

bool operator==(const Ssc32Config& a, const Ssc32Config& b);
bool operator==(const I2cConfig& a, const I2cConfig& b);
bool operator==(const BratConfig& a, const BratConfig& b);

// The text of docs/brat.md's default (also installed as firmware/pi/brat.json).
const std::string& default_brat_config_json();
BratConfig default_brat_config();
// Every key is required and no other key is accepted: a typo must not silently fall back.
BratConfig parse_brat_config(const std::string& json_text);
BratConfig load_brat_config(const std::string& path);
// Re-checks a config after command-line overrides; throws ConfigError like the parser.
void validate_brat_config(const BratConfig& config);

// The SSC-32's baud rates (its jumpers), as error messages and --help list them.
bool is_supported_ssc32_baud(int baud);
constexpr const char* kSsc32Bauds = "9600, 38400, 115200";

// pulse = 1500 + direction * (logical - 1500) + offset_us, clamped to 500..2500.
int logical_to_pulse(const JointConfig& joint, int logical_us);
// The inverse: logical = 1500 + direction * (pulse - offset_us - 1500).
int pulse_to_logical(const JointConfig& joint, int pulse_us);

}  // namespace gaitlab::pi
