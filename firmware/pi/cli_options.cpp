#include "firmware/pi/cli_options.hpp"

#include <CLI/CLI.hpp>
#include <charconv>

#include "firmware/pi/brat_config.hpp"
#include "firmware/pi/host_link.hpp"

namespace gaitlab::pi {
namespace {

// Checked on the text, so that "fast", "-5" or "9600x" is refused with its value instead of
// failing CLI11's conversion without it.
std::optional<int> positive_int(const std::string& text) {
  int v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v <= 0) return std::nullopt;
  return v;
}

CLI::Validator positive_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return positive_int(text) ? "" : "'" + text + "' is not a positive integer";
      },
      "");
}

CLI::Validator ssc32_baud() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::optional<int> v = positive_int(text);
        if (!v) return "'" + text + "' is not a positive integer";
        if (!is_supported_ssc32_baud(*v)) return "'" + text + "' is not one of " + kSsc32Bauds;
        return "";
      },
      "");
}

CLI::Validator listen_url() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        try {
          (void)parse_listen_url(text);
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
        return "";
      },
      "");
}

constexpr const char* kDevices = "Devices (override the config file)";
constexpr const char* kHostLink = "Host link (exactly one of --link and --listen)";

void describe(CLI::App& app, CliOptions& o) {
  app.add_option("--config", o.config_path,
                 "Channel map and ports (docs/brat.md); default: the built-in brat.json")
      ->type_name("FILE");
  app.add_option("--ssc32", o.ssc32_port, "SSC-32 serial port (overrides ssc32.port)")
      ->type_name("PORT")
      ->group(kDevices);
  app.add_option("--ssc32-baud", o.ssc32_baud,
                 std::string("SSC-32 baud rate, ") + kSsc32Bauds + " (overrides ssc32.baud)")
      ->type_name("N")
      ->check(ssc32_baud())
      ->group(kDevices);
  app.add_option("--i2c", o.i2c,
                 "/dev/i2c-N, or unix:PATH for the emulator's socket (overrides i2c.device)")
      ->type_name("BUS")
      ->group(kDevices);
  app.add_option("--link", o.link, "Host link on a serial device, e.g. /dev/ttyGS0")
      ->type_name("DEV")
      ->group(kHostLink);
  app.add_option("--link-baud", o.link_baud, "Its baud rate")
      ->type_name("N")
      ->check(positive_integer())
      ->capture_default_str()
      ->group(kHostLink);
  app.add_option("--listen", o.listen,
                 "Host link over TCP, one host session at a time, e.g. tcp://0.0.0.0:5760")
      ->type_name("URL")
      ->check(listen_url())
      ->group(kHostLink);
  app.add_option("--secret-file", o.secret_file,
                 "--listen only: HELLOs must answer a challenge with this file's secret (a file "
                 "other users cannot read: chmod 600)")
      ->type_name("PATH")
      ->group(kHostLink);
  app.add_flag("--self-test", o.self_test,
               "Check the program's own code paths without hardware, then exit");
  app.footer("Exit codes: 0 ok, 1 runtime failure, 2 usage.");
}

constexpr const char* kDescription =
    "brat-node: the node core on the BRAT's Raspberry Pi, driving its SSC-32 and MPU6050 and "
    "talking to hostd (docs/brat.md)";

// The rules between flags, which a flag alone cannot check.
void check_combination(const CliOptions& o) {
  if (o.link && o.listen) {
    throw UsageError("--link '" + *o.link + "' and --listen '" + *o.listen + "' exclude each other");
  }
  if (!o.link && !o.listen) throw UsageError("one of --link DEV or --listen tcp://HOST:PORT is required");
  // The serial link is a cable to one host: nothing on it answers a challenge.
  if (o.secret_file && o.link) {
    throw UsageError("--secret-file '" + *o.secret_file + "' applies to --listen only, not to --link '" +
                     *o.link + "'");
  }
}

}  // namespace

std::string usage_text() {
  CliOptions unused;
  CLI::App app{kDescription, "brat-node"};
  describe(app, unused);
  return app.help();
}

CliOptions parse_cli(const std::vector<std::string>& args) {
  CliOptions o;
  CLI::App app{kDescription, "brat-node"};
  describe(app, o);
  // CLI11 takes the arguments last first.
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    o.help = true;
    return o;
  } catch (const CLI::ArgumentMismatch& e) {
    // CLI11 takes whatever follows an option as its value, so only the last argument can lack one.
    const CLI::Option* last = args.empty() ? nullptr : app.get_option_no_throw(args.back());
    if (last != nullptr && last->get_expected_min() > 0) throw UsageError(args.back() + " needs a value");
    throw UsageError(e.what());
  } catch (const CLI::ParseError& e) {
    throw UsageError(e.what());
  }
  if (!o.self_test) check_combination(o);
  return o;
}

}  // namespace gaitlab::pi
