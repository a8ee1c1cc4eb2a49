#pragma once
// brat-node's command line (CLI11). Flags override the config file; every error names the offending
// flag and value.
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gaitlab::pi {

// A usage error: brat-node prints it with the usage text and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr int kDefaultLinkBaud = 250000;

struct CliOptions {
  std::optional<std::string> config_path;
  std::optional<std::string> ssc32_port;
  std::optional<int> ssc32_baud;  // one of the SSC-32's rates (is_supported_ssc32_baud)
  std::optional<std::string> i2c;
  std::optional<std::string> link;    // serial device
  int link_baud = kDefaultLinkBaud;
  std::optional<std::string> listen;  // tcp://HOST:PORT, checked by parse_listen_url
  std::optional<std::string> secret_file;  // the TCP link's shared secret (docs/brat.md)
  bool self_test = false;
  bool help = false;
};

// args excludes argv[0]. Throws UsageError.
CliOptions parse_cli(const std::vector<std::string>& args);
// What --help prints: every flag with its default.
std::string usage_text();

}  // namespace gaitlab::pi
