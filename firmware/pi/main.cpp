// brat-node: the node core on the Raspberry Pi, driving the BRAT's SSC-32 and MPU6050 and talking
// to hostd over a serial link or TCP (docs/brat.md).
#include <poll.h>
#include <signal.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "firmware/core/node.hpp"
#include "firmware/pi/brat_config.hpp"
#include "firmware/pi/brat_hal.hpp"
#include "firmware/pi/cli_options.hpp"
#include "firmware/pi/host_link.hpp"
#include "firmware/pi/i2c_bus.hpp"
#include "firmware/pi/mpu6050.hpp"
#include "firmware/pi/secret_file.hpp"
#include "firmware/pi/self_test.hpp"
#include "firmware/pi/ssc32_driver.hpp"
#include "firmware/pi/tcp_host_link.hpp"

namespace {

using namespace gaitlab;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kPollTimeoutMs = 1;
constexpr const char* kSeeHelp = "run brat-node --help for every flag\n";

volatile sig_atomic_t g_stop_signal = 0;
void on_signal(int sig) { g_stop_signal = sig; }

void log_line(const std::string& line) { std::cerr << "brat-node: " << line << std::endl; }

pi::BratConfig load_config(const pi::CliOptions& o) {
  pi::BratConfig c = o.config_path ? pi::load_brat_config(*o.config_path) : pi::default_brat_config();
  if (o.ssc32_port) c.ssc32.port = *o.ssc32_port;
  if (o.ssc32_baud) c.ssc32.baud = *o.ssc32_baud;  // a rate the SSC-32 has (parse_cli)
  if (o.i2c) c.i2c.device = *o.i2c;
  pi::validate_brat_config(c);
  return c;
}

int run(const pi::CliOptions& opts) {
  const pi::BratConfig config = load_config(opts);
  // Read before any hardware is touched: a bad secret file is a usage error, not a half start.
  pi::TcpLinkOptions tcp_options;
  if (opts.secret_file) tcp_options.secret = pi::read_secret_file(*opts.secret_file);

  pi::TtyByteLink ssc32_port(config.ssc32.port, config.ssc32.baud);
  pi::Ssc32Driver ssc32(ssc32_port, std::chrono::milliseconds(config.ssc32.reply_timeout_ms));
  std::string version;
  if (const pi::Ssc32Status s = ssc32.version(version); s != pi::Ssc32Status::Ok) {
    log_line("SSC-32 on " + config.ssc32.port + " at " + std::to_string(config.ssc32.baud) +
             " baud did not answer VER: " + pi::ssc32_status_name(s));
    return kExitFailure;
  }
  log_line("SSC-32 on " + config.ssc32.port + ": " + version);

  std::unique_ptr<pi::I2cBus> bus = pi::open_i2c_bus(config.i2c.device);
  pi::Mpu6050 imu(*bus, static_cast<uint8_t>(config.i2c.address));
  if (imu.init() == pi::Mpu6050Status::Ok) {
    log_line("MPU6050 on " + config.i2c.device + " ready");
  } else {
    // Not fatal: each session start re-probes it and reports FAULT SensorMissing to the host.
    log_line("MPU6050 on " + config.i2c.device + " missing (WHO_AM_I " +
             std::to_string(imu.last_who_am_i()) + ")");
  }

  pi::BratHal hal(config, ssc32, &imu);
  hal.set_log_sink(log_line);
  node::Node node(hal, pi::brat_board_info(config));

  std::unique_ptr<pi::HostLink> link;
  if (opts.link) {
    link = std::make_unique<pi::SerialHostLink>(*opts.link, opts.link_baud, log_line);
  } else {
    link = std::make_unique<pi::TcpHostLink>(pi::parse_listen_url(*opts.listen), log_line,
                                             std::move(tcp_options));
  }
  log_line("host link on " + link->describe() +
           (opts.secret_file ? ", HELLOs authenticated with " + *opts.secret_file : ""));

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  std::vector<pollfd> fds;
  uint8_t buf[512];
  // The node takes a bounded number of bytes per poll (a flood must not starve the loop); what it
  // left is already read from the socket, so the next pass must not sleep on the descriptors.
  bool input_left = false;
  while (g_stop_signal == 0) {
    fds.clear();
    link->add_poll_fds(fds);
    (void)::poll(fds.data(), fds.size(), input_left ? 0 : kPollTimeoutMs);
    for (size_t n; (n = link->read(buf, sizeof buf)) > 0;) hal.push_from_host(buf, n);
    input_left = node.poll();
    link->set_node_in_session(node.state() != proto::NodeState::NoSession);
    hal.set_link_challenge(link->challenge());
    hal.service(node);
    for (size_t n; (n = hal.take_for_host(buf, sizeof buf)) > 0;) link->write(buf, n);
  }
  log_line(std::string("stopping on ") + (g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM") +
           ", holding pose");
  hal.joints_stop();
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  pi::CliOptions opts;
  try {
    opts = pi::parse_cli(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const pi::UsageError& e) {
    std::cerr << "brat-node: " << e.what() << "\n" << kSeeHelp;
    return kExitUsage;
  }
  if (opts.help) {
    std::cout << pi::usage_text();
    return kExitOk;
  }
  if (opts.self_test) {
    std::string failure;
    if (!pi::run_self_test(failure)) {
      std::cerr << "brat-node self-test: FAILED: " << failure << "\n";
      return kExitFailure;
    }
    std::cout << "brat-node self-test: ok" << std::endl;
    return kExitOk;
  }
  try {
    return run(opts);
  } catch (const pi::UsageError& e) {
    std::cerr << "brat-node: " << e.what() << "\n" << kSeeHelp;
    return kExitUsage;
  } catch (const pi::ConfigError& e) {
    std::cerr << "brat-node: config: " << e.what() << "\n";
    return kExitUsage;
  } catch (const pi::SecretFileError& e) {
    std::cerr << "brat-node: --secret-file: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "brat-node: " << e.what() << "\n";
    return kExitFailure;
  }
}
