#pragma once
// node::Hal for the BRAT (docs/brat.md): the host link's byte queues, a steady microsecond clock,
// the six servos through the SSC-32 (logical us <-> channel pulses by the channel map) and the
// MPU6050. Controller and sensor trouble is noted here and raised by service() from the main loop,
// never from inside a Node call.
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "firmware/core/node.hpp"
#include "firmware/pi/brat_config.hpp"
#include "firmware/pi/mpu6050.hpp"
#include "firmware/pi/ssc32_driver.hpp"

namespace gaitlab::pi {

constexpr uint8_t kFwMajor = 0;
constexpr uint8_t kFwMinor = 1;
constexpr uint8_t kFwPatch = 0;

// CAPABILITIES of the BRAT: six ServoMicros joints limited to the config's logical min/max.
node::BoardInfo brat_board_info(const BratConfig& config);
// One line for stderr, e.g. "link timeout: 251 ms without a valid frame".
std::string describe_event(node::Event event, uint16_t detail);

class BratHal final : public node::Hal {
 public:
  using ClockUs = std::function<uint64_t()>;
  using LogSink = std::function<void(const std::string&)>;
  // Q is polled at most this often while a move runs, to keep the 115200 link free for moves.
  static constexpr uint64_t kBusyPollIntervalUs = 5000;
  static constexpr size_t kMaxPendingForHost = 64 * 1024;

  // imu may be null (no sensor bus): accel_read fails and each session start reports SensorMissing.
  // clock defaults to std::chrono::steady_clock.
  BratHal(const BratConfig& config, Ssc32Driver& ssc32, Mpu6050* imu, ClockUs clock = {});

  // --- node::Hal ---
  size_t serial_read(uint8_t* buf, size_t cap) override;
  uint32_t micros() override { return static_cast<uint32_t>(clock_()); }
  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override;
  bool joints_busy() override;
  void joints_read(int16_t* positions, uint8_t count) override;
  void joints_stop() override;
  bool accel_read(int16_t raw[3]) override;
  void on_event(node::Event event, uint16_t detail) override;
  // What the node's HEARTBEATs carry for the owning connection to answer (HostLink::challenge).
  uint32_t link_challenge() override { return link_challenge_; }

  // --- the host link's side ---
  void push_from_host(const uint8_t* data, size_t len);
  size_t take_for_host(uint8_t* out, size_t cap);
  size_t pending_for_host() const { return to_host_.size(); }
  void set_link_challenge(uint32_t challenge) { link_challenge_ = challenge; }

  // --- the main loop's side ---
  // Call after every Node::poll(): raises FAULT ControllerSilent once when the SSC-32 stops
  // answering (again only after it answered in between, or for a command that finds it still
  // broken), and re-probes the MPU6050 at every session start, raising FAULT SensorMissing when it
  // is absent.
  void service(node::Node& node);
  void set_log_sink(LogSink sink) { log_ = std::move(sink); }
  bool controller_ok() const { return controller_ok_; }
  Ssc32Status last_controller_error() const { return last_error_; }
  const std::vector<int>& channels() const { return channels_; }

 protected:
  size_t serial_tx_free() override;
  size_t serial_write(const uint8_t* data, size_t len) override;

 private:
  // A reply proves the controller is alive; a write alone does not.
  void note_reply(Ssc32Status status);
  void note_write(Ssc32Status status);
  void log(const std::string& line) {
    if (log_) log_(line);
  }

  BratConfig config_;
  Ssc32Driver& ssc32_;
  Mpu6050* imu_;
  ClockUs clock_;
  LogSink log_;
  std::vector<int> channels_;  // SSC-32 channel of each protocol joint
  std::vector<int16_t> last_positions_;
  std::deque<uint8_t> from_host_;
  std::deque<uint8_t> to_host_;
  bool moving_ = false;
  uint64_t last_busy_poll_us_ = 0;
  bool controller_ok_ = true;
  bool controller_fault_pending_ = false;
  Ssc32Status last_error_ = Ssc32Status::Ok;
  bool session_started_ = false;
  uint32_t link_challenge_ = 0;
};

}  // namespace gaitlab::pi
