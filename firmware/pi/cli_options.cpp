#include "firmware/pi/cli_options.hpp"

#include <charconv>

#include "firmware/pi/host_link.hpp"

namespace gaitlab::pi {
namespace {

int parse_positive(const std::string& flag, const std::string& value) {
  int v = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || end != value.data() + value.size() || v <= 0) {
    throw UsageError(flag + " '" + value + "' is not a positive integer");
  }
  return v;
}

}  // namespace

const char* usage_text() {
  return "usage: brat-node [--config FILE] [--ssc32 PORT] [--ssc32-baud N] [--i2c /dev/i2c-N|unix:PATH]\n"
         "                 (--link DEV [--link-baud N] | --listen tcp://HOST:PORT [--secret-file PATH])\n"
         "                 [--self-test] [--help]\n"
         "  --config FILE    channel map and ports (docs/brat.md); default: the built-in brat.json\n"
         "  --ssc32 PORT     SSC-32 serial port (overrides ssc32.port)\n"
         "  --ssc32-baud N   9600, 38400 or 115200 (overrides ssc32.baud)\n"
         "  --i2c BUS        /dev/i2c-N or unix:PATH for the emulator's socket (overrides i2c.device)\n"
         "  --link DEV       host link on a serial device, e.g. /dev/ttyGS0\n"
         "  --link-baud N    its baud rate (default 250000)\n"
         "  --listen URL     host link over TCP, one host session at a time, e.g. tcp://0.0.0.0:5760\n"
         "  --secret-file F  HELLOs over TCP must answer a challenge with this file's secret\n"
         "                   (a file other users cannot read: chmod 600)\n"
         "  --self-test      check the program's own code paths without hardware, then exit\n"
         "exit codes: 0 ok, 1 runtime failure, 2 usage\n";
}

CliOptions parse_cli(const std::vector<std::string>& args) {
  CliOptions o;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--self-test") {
      o.self_test = true;
    } else if (a == "--config") {
      o.config_path = value();
    } else if (a == "--ssc32") {
      o.ssc32_port = value();
    } else if (a == "--ssc32-baud") {
      o.ssc32_baud = parse_positive(a, value());
    } else if (a == "--i2c") {
      o.i2c = value();
    } else if (a == "--link") {
      o.link = value();
    } else if (a == "--link-baud") {
      o.link_baud = parse_positive(a, value());
    } else if (a == "--secret-file") {
      o.secret_file = value();
    } else if (a == "--listen") {
      o.listen = value();
      try {
        (void)parse_listen_url(*o.listen);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    } else {
      throw UsageError("unknown argument '" + a + "'");
    }
  }
  if (o.help || o.self_test) return o;
  if (o.link && o.listen) throw UsageError("--link '" + *o.link + "' and --listen '" + *o.listen + "' exclude each other");
  if (!o.link && !o.listen) throw UsageError("one of --link DEV or --listen tcp://HOST:PORT is required");
  // The serial link is a cable to one host: nothing on it answers a challenge.
  if (o.secret_file && o.link) {
    throw UsageError("--secret-file '" + *o.secret_file + "' applies to --listen only, not to --link '" +
                     *o.link + "'");
  }
  return o;
}

}  // namespace gaitlab::pi
