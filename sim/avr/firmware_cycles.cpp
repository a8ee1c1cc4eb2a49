#include "sim/avr/firmware_cycles.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "common/frame.hpp"
#include "sim/avr/elf_file.hpp"

namespace gaitlab::sim {
namespace {

namespace proto = gaitlab::proto;

constexpr const char* kPollSymbol = "_ZN7gaitlab4node4Node4pollEv";  // gaitlab::node::Node::poll()
constexpr uint64_t kMs = AvrBoard::kClockHz / 1000;
constexpr int kSamples = 21;

uint64_t median(std::vector<uint64_t> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

proto::JointCommand zero_command() {
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.duration_ms = 0;
  cmd.count = MegaModel::kJoints;
  return cmd;
}

// A host on the board's own clock, with the two things a profiler needs: the main loop's
// iterations (entries into Node::poll) and the cycle of every byte on RX0/TX0.
struct Rig {
  explicit Rig(const AvrSimOptions& options) : board(options) {
    const auto poll = elf_symbol_address(options.elf_path, kPollSymbol);
    if (!poll) throw std::runtime_error("firmware '" + options.elf_path + "' has no symbol " + kPollSymbol + " to count");
    board.count_pc(*poll);
    board.set_byte_tap([this](bool to_board, uint8_t byte, uint64_t cycle) {
      if (to_board) {
        if (byte == 0) last_frame_in_cycle = cycle;  // the delimiter ends a frame
      } else {
        if (first_out_after_in == 0 && cycle > last_frame_in_cycle) first_out_after_in = cycle;
        if (from_board.push(byte)) frames.push_back(from_board.frame());
      }
    });
  }
  template <typename T>
  size_t send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = writer.write(msg, buf, sizeof buf);
    board.receive_from_host(buf, n);
    return n;
  }
  void run_cycles(uint64_t n) {
    board.run_for(static_cast<double>(n) / AvrBoard::kClockHz);
    uint8_t sink[512];
    while (board.take_for_host(sink, sizeof sink) > 0) {
    }
  }
  template <typename T>
  size_t count(size_t from = 0) const {
    size_t n = 0;
    for (size_t i = from; i < frames.size(); ++i) {
      T msg{};
      if (proto::decode_frame(frames[i], msg)) ++n;
    }
    return n;
  }

  AvrBoard board;
  proto::FrameWriter writer;
  proto::FrameReceiver from_board;
  std::vector<proto::Frame> frames;
  uint64_t last_frame_in_cycle = 0;
  uint64_t first_out_after_in = 0;
};

// Main-loop iterations cost `idle` cycles each when nothing happens; over a window, the cycles not
// spent on iterations are the work the traffic caused, its UART ISRs included. The 4 kHz step ISR
// (timed on its PB4 probe) runs whatever the traffic and is taken out of both.
struct LoopMeter {
  Rig& rig;
  double idle = 0.0;
  uint64_t start_cycle = 0, start_hits = 0, start_isr = 0;
  void begin() {
    start_cycle = rig.board.cycles();
    start_hits = rig.board.pc_hits();
    start_isr = rig.board.isr_stats().total_cycles;
  }
  uint64_t iterations() const { return rig.board.pc_hits() - start_hits; }
  uint64_t elapsed() const { return rig.board.cycles() - start_cycle - (rig.board.isr_stats().total_cycles - start_isr); }
  double work() const { return static_cast<double>(elapsed()) - idle * static_cast<double>(iterations()); }
};

void keep_alive(Rig& rig) {
  rig.send(proto::Heartbeat{});
  rig.run_cycles(5 * kMs);
}

// Cycles per main-loop iteration with no traffic (the step ISR's excluded): the median over 1 ms
// slices, so the slice with the firmware's own 100 ms HEARTBEAT does not count.
double idle_iteration_cycles(Rig& rig) {
  std::vector<uint64_t> per_iteration_x100;
  for (int k = 0; k < 60; ++k) {
    if (k % 20 == 0) keep_alive(rig);
    LoopMeter m{rig};
    m.begin();
    rig.run_cycles(kMs);
    if (m.iterations() > 0) per_iteration_x100.push_back(m.elapsed() * 100 / m.iterations());
  }
  return static_cast<double>(median(per_iteration_x100)) / 100.0;
}

struct FrameCost {
  uint64_t work_cycles;     // median CPU cycles the frame cost, reply included
  uint64_t latency_cycles;  // median cycles from its last byte in the FIFO to the reply's first byte out
};

// Sends `send` in a window of `window` cycles, kSamples times, and measures each window.
template <typename Send>
FrameCost frame_cost(Rig& rig, double idle, uint64_t window, Send send) {
  std::vector<uint64_t> work, latency;
  for (int k = 0; k < kSamples; ++k) {
    if (k % 4 == 0) keep_alive(rig);
    LoopMeter m{rig, idle};
    m.begin();
    rig.first_out_after_in = 0;
    send();
    rig.run_cycles(window);
    work.push_back(static_cast<uint64_t>(std::max(0.0, m.work())));
    if (rig.first_out_after_in > rig.last_frame_in_cycle) latency.push_back(rig.first_out_after_in - rig.last_frame_in_cycle);
  }
  return {median(work), median(latency)};
}

// Commands back to back at `rate_hz` (heartbeats every 100 ms among them) for `count` commands:
// true when every one got its SENSOR_SAMPLE and nothing overran.
bool sustains(const AvrSimOptions& options, double rate_hz, int count, nlohmann::json& detail) {
  Rig rig(options);
  rig.run_cycles(300 * kMs);
  rig.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 1, 0, {}});
  rig.run_cycles(20 * kMs);
  const size_t from = rig.frames.size();
  const auto period = static_cast<uint64_t>(AvrBoard::kClockHz / rate_hz);
  uint64_t next_heartbeat = rig.board.cycles();
  for (int i = 0; i < count; ++i) {
    if (rig.board.cycles() >= next_heartbeat) {
      rig.send(proto::Heartbeat{});
      next_heartbeat += 100 * kMs;
    }
    rig.send(zero_command());
    rig.run_cycles(period);
  }
  rig.run_cycles(50 * kMs);
  const size_t samples = rig.count<proto::SensorSample>(from);
  uint16_t fw_overruns = 0;
  for (size_t i = from; i < rig.frames.size(); ++i) {
    proto::Heartbeat hb{};
    if (proto::decode_frame(rig.frames[i], hb)) fw_overruns = hb.rx_overruns;
  }
  detail = {{"rate_hz", rate_hz}, {"commands", count}, {"samples", samples}, {"nacks", rig.count<proto::Nack>(from)},
            {"rx_bytes_lost", rig.board.rx_bytes_lost()}, {"firmware_rx_overruns", fw_overruns},
            {"resets", rig.board.resets()}};
  return samples == static_cast<size_t>(count) && rig.board.rx_bytes_lost() == 0 && fw_overruns == 0 &&
         rig.board.resets() == 0;
}

// Cycles per flash function over `times` runs of `what`, per run.
template <typename What>
std::vector<double> function_cycles(Rig& rig, const std::vector<ElfFunction>& functions, int times, What what) {
  std::vector<uint64_t> words(1 << 17);  // the ATmega2560's 128 Ki flash words
  rig.board.set_pc_profile(&words);
  for (int k = 0; k < times; ++k) what();
  rig.board.set_pc_profile(nullptr);
  std::vector<double> out;
  for (const auto& f : functions) {
    uint64_t sum = 0;
    for (uint32_t w = f.address / 2; w < (f.address + f.size) / 2 && w < words.size(); ++w) sum += words[w];
    out.push_back(static_cast<double>(sum) / times);
  }
  return out;
}

// The functions that took the most cycles more with the traffic than without it.
nlohmann::json top_extra(const std::vector<ElfFunction>& functions, const std::vector<double>& busy,
                         const std::vector<double>& idle) {
  std::vector<std::pair<double, std::string>> extra;
  for (size_t i = 0; i < functions.size(); ++i) {
    if (busy[i] - idle[i] > 0.0) extra.emplace_back(busy[i] - idle[i], functions[i].name);
  }
  std::sort(extra.rbegin(), extra.rend());
  nlohmann::json top = nlohmann::json::array();
  for (size_t i = 0; i < extra.size() && i < 8; ++i) {
    top.push_back({{"function", extra[i].second}, {"extra_cycles", static_cast<int64_t>(extra[i].first)}});
  }
  return top;
}

}  // namespace

nlohmann::json measure_firmware_cycles(const AvrSimOptions& options) {
  Rig rig(options);
  rig.run_cycles(300 * kMs);
  rig.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 1, 0, {}});
  rig.run_cycles(20 * kMs);
  if (rig.count<proto::Capabilities>() == 0) throw std::runtime_error("the firmware did not answer HELLO");

  const double idle = idle_iteration_cycles(rig);
  uint8_t scratch[proto::kMaxWireFrame];
  proto::FrameWriter sizer;
  const size_t command_bytes = sizer.write(zero_command(), scratch, sizeof scratch);
  const size_t heartbeat_bytes = sizer.write(proto::Heartbeat{}, scratch, sizeof scratch);
  // A window long enough for the frame in, the work and the reply out at the line rate.
  const uint64_t window = 10 * kMs;
  const size_t samples_before = rig.count<proto::SensorSample>();
  const FrameCost cmd = frame_cost(rig, idle, window, [&] { rig.send(zero_command()); });
  const size_t samples = rig.count<proto::SensorSample>() - samples_before;
  const FrameCost hb = frame_cost(rig, idle, window, [&] { rig.send(proto::Heartbeat{}); });
  // Where a command-and-sample cycle's cycles go: a PC profile of its windows against idle ones.
  const auto functions = elf_functions(options.elf_path);
  keep_alive(rig);
  const auto busy_profile = function_cycles(rig, functions, 8, [&] {
    rig.send(zero_command());
    rig.run_cycles(window);
  });
  keep_alive(rig);
  const auto idle_profile = function_cycles(rig, functions, 8, [&] { rig.run_cycles(window); });
  size_t sample_bytes = 0;
  for (const auto& f : rig.frames) {
    proto::SensorSample s{};
    if (proto::decode_frame(f, s)) {
      sample_bytes = sizer.write(s, scratch, sizeof scratch);
      break;
    }
  }

  // The highest rate (1 Hz resolution) at which 200 commands back to back all get their sample.
  const double line_cycles_per_byte = static_cast<double>(AvrBoard::kClockHz) / 25000.0;
  const double rx_bound_hz = AvrBoard::kClockHz / (line_cycles_per_byte * static_cast<double>(command_bytes));
  double lo = 50.0, hi = rx_bound_hz;
  nlohmann::json at_lo, probe;
  if (!sustains(options, lo, 200, at_lo)) {
    lo = 0.0;
  } else {
    while (hi - lo > 1.0) {
      const double mid = (lo + hi) / 2.0;
      if (sustains(options, mid, 200, probe)) {
        lo = mid;
        at_lo = probe;
      } else {
        hi = mid;
      }
    }
  }
  nlohmann::json above;
  sustains(options, lo + 2.0, 200, above);

  return {{"bench", "firmware-cycles"},
          {"elf", options.elf_path},
          {"clock_hz", AvrBoard::kClockHz},
          {"idle_loop_iteration_cycles", idle},
          {"step_isr_mean_cycles", rig.board.isr_stats().mean_cycles()},
          {"command_and_sample",
           {{"command_bytes", command_bytes},
            {"sample_bytes", sample_bytes},
            {"samples_answered", samples},
            {"of", kSamples},
            {"work_cycles", cmd.work_cycles},
            {"latency_cycles_last_byte_in_to_first_byte_out", cmd.latency_cycles}}},
          {"heartbeat", {{"bytes", heartbeat_bytes}, {"work_cycles", hb.work_cycles}}},
          {"command_and_sample_by_function", top_extra(functions, busy_profile, idle_profile)},
          {"max_command_rate_hz", static_cast<int>(lo)},
          {"at_max", at_lo},
          {"above_max", above},
          {"line_rate_bounds_hz",
           {{"commands_in", rx_bound_hz},
            {"samples_out", sample_bytes ? AvrBoard::kClockHz / (line_cycles_per_byte * static_cast<double>(sample_bytes)) : 0.0}}}};
}

}  // namespace gaitlab::sim
