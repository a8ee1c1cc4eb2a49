#pragma once
// What the HIL tests share: the firmware ELF and the harness's own fixture ELFs, the JSON events of
// gaitlab-avr-sim, and an in-process host that talks to an AvrBoard on simulated time only.
#include <catch2/catch.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "sim/avr/avr_board.hpp"

namespace gaitlab::test {

inline const std::filesystem::path kElf =
    std::filesystem::path(GAITLAB_SOURCE_DIR) / "build-mega/firmware/mega/gaitlab-mega.elf";

inline void require_elf() {
  INFO("no firmware at " << kElf.string()
                         << ": build the firmware first: cmake --preset mega && cmake --build build-mega");
  REQUIRE(std::filesystem::exists(kElf));
}

// tests/hil/fixtures/fixtures.S built with -DFIXTURE_<name> (tests/hil/CMakeLists.txt).
inline std::filesystem::path fixture_elf(const std::string& name) {
  return std::filesystem::path(GAITLAB_HIL_FIXTURE_DIR) / (name + ".elf");
}

inline std::vector<nlohmann::json> events(const std::string& out, const std::string& name) {
  std::vector<nlohmann::json> found;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    try {
      auto j = nlohmann::json::parse(line);
      if (j.value("event", "") == name) found.push_back(std::move(j));
    } catch (const nlohmann::json::exception&) {
    }
  }
  return found;
}

inline size_t count_events(const std::string& out, const std::string& name) { return events(out, name).size(); }

inline sim::AvrSimOptions firmware_options() {
  sim::AvrSimOptions options;
  options.elf_path = kElf.string();
  return options;
}

// An in-process host for AvrBoard: frames in, frames out, on simulated time only. Every frame the
// firmware sends is kept (frames), and every event the board emits (seen).
struct InProcessHost {
  explicit InProcessHost(sim::AvrBoard& b) : board(b) {
    board.set_event_sink([this](const nlohmann::json& e) { seen.push_back(e); });
  }
  template <typename T>
  void send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = writer.write(msg, buf, sizeof buf);
    board.receive_from_host(buf, n);
  }
  // Runs `sim_s`, collecting the firmware's frames; heartbeats every 100 ms if `heartbeats`.
  void run(double sim_s, bool heartbeats = true) {
    const double end = board.sim_time_s() + sim_s;
    while (board.sim_time_s() < end && board.running()) {
      if (heartbeats && board.sim_time_s() >= next_heartbeat_s) {
        send(proto::Heartbeat{});
        next_heartbeat_s = board.sim_time_s() + 0.1;
      }
      // At least a microsecond: a slice that rounds to zero cycles would never reach `end`.
      board.run_for(std::max(1e-6, std::min(0.01, end - board.sim_time_s())));
      drain();
    }
  }
  // Runs in 10 ms slices with heartbeats every 100 ms until a frame of type T arrives.
  template <typename T>
  std::optional<T> run_until(double max_sim_s, bool heartbeats = true) {
    const double end = board.sim_time_s() + max_sim_s;
    size_t checked = frames.size();
    while (board.sim_time_s() < end && board.running()) {
      run(0.01, heartbeats);
      for (; checked < frames.size(); ++checked) {
        T msg{};
        if (proto::decode_frame(frames[checked], msg)) return msg;
      }
    }
    return std::nullopt;
  }
  void drain() {
    uint8_t buf[256];
    for (size_t n; (n = board.take_for_host(buf, sizeof buf)) > 0;) {
      for (size_t i = 0; i < n; ++i) {
        if (rx.push(buf[i])) frames.push_back(rx.frame());
      }
    }
  }
  template <typename T>
  std::vector<T> received() const {
    std::vector<T> out;
    for (const auto& f : frames) {
      T msg{};
      if (proto::decode_frame(f, msg)) out.push_back(msg);
    }
    return out;
  }
  size_t count_seen(const std::string& name) const {
    return static_cast<size_t>(std::count_if(seen.begin(), seen.end(), [&](const auto& e) { return e["event"] == name; }));
  }
  // The board's own start-up (its first heartbeat), then a HELLO answered by CAPABILITIES.
  std::optional<proto::Capabilities> start_session(uint32_t nonce) {
    if (board.sim_time_s() < 0.3) run(0.3 - board.sim_time_s(), false);
    send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, nonce, 0, {}});
    return run_until<proto::Capabilities>(2.0);
  }

  sim::AvrBoard& board;
  proto::FrameWriter writer;
  proto::FrameReceiver rx;
  std::vector<proto::Frame> frames;
  std::vector<nlohmann::json> seen;
  double next_heartbeat_s = 0.0;
};

}  // namespace gaitlab::test
