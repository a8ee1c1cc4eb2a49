#pragma once
// The emulated board: the node core (firmware/core) running on a simulated HAL (MegaSimHal over a
// MegaModel, or BratSimHal over a BratModel). Bytes in and out are exactly what a real board sends
// over its serial port, so hostd can use it in-process or through the pty program (gaitlab-emu) and
// cannot tell it from hardware.
//
// Timing.
//   SHARED CLOCK (hostd in-process, run_until_us): the host's session waits on the emulator's own
//     clock, so host timers, the node's clock and the physics are one simulated time: physics
//     steps whenever that time moves, the host's heartbeats arrive when their time comes, and
//     time moves only while the host waits for the board. Deterministic for a seed and the
//     host's calls; nothing is injected on the host's behalf.
//   LOCKSTEP (advance()'s default, for gaitlab-emu behind a pty, whose host lives on the wall
//     clock): physics steps only while a command executes (on the Mega: until the firmware's
//     StepperBank arrives), as fast as the CPU allows, whatever the wall time; so the sequence of
//     samples is a pure function of the seed and the commands. While idle the physics is frozen
//     and the sim clock advances by the wall time passed to advance(), so heartbeats flow and the
//     watchdog fires when the host is silent.
//     Keepalive: while advance() runs a command the host across the pty cannot speak (its bytes
//     wait in the pty), so the emulator refreshes the node's watchdog on the host's behalf every
//     heartbeat period of sim time, with a HEARTBEAT frame of its own into the node's receive
//     queue. A command longer than the heartbeat timeout would otherwise always fault. For the
//     same reason a frame the host sends while a command runs (an ESTOP, say) is handled when the
//     command has completed, which takes little wall time. The shared clock needs none of this.
//   REALTIME: physics and the sim clock follow the wall clock (advance() steps floor(elapsed/dt)).
//
// Events (the sink gets one JSON object each; every one carries "sim_time_s"):
//   {"event":"session","nonce":N}            a HELLO was accepted (nonce from the host's HELLO)
//   {"event":"session_refused","host_version":V}
//   {"event":"link_timeout","motors":"off","silent_ms":N}
//   {"event":"estop","reason":R}  {"event":"estop_cleared"}
//   {"event":"bad_frame","count":N}          the node's running count of dropped frames
//   {"event":"fault","code":"tilt"|"sensor_read"|...}
//   {"event":"clamped","mask":M}             joints clamped to their soft limits
// gaitlab-emu adds "listening" and "exit".
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/brat/brat_model.hpp"
#include "firmware/core/hal.hpp"
#include "sim/mega/mega_model.hpp"

namespace gaitlab::sim {

struct EmuOptions {
  std::string robot = "mega";
  uint64_t seed = 1;
  bool realtime = false;
  uint16_t heartbeat_timeout_ms = 250;
  // The Mega's world pushes its body now and then (sim/mega/push_schedule.hpp). Off: the
  // undisturbed rig of seed 002.
  bool pushes = false;
};

// The BRAT's logical joint limits when no brat.json says otherwise (docs/brat.md).
std::array<proto::JointSpec, 6> brat_default_limits();

class Emulator {
 public:
  // Throws std::invalid_argument naming an unknown robot.
  explicit Emulator(const EmuOptions& options);
  ~Emulator();
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  void receive_from_host(const uint8_t* data, size_t len);
  size_t take_for_host(uint8_t* out, size_t cap);  // bytes the node sent
  void advance(double wall_elapsed_s);
  // Shared clock: runs node and physics one step at a time until the clock reaches `until_us` or
  // the node has bytes for the host (then at once). Returns the clock, which may pass `until_us`
  // by less than a physics step.
  uint64_t run_until_us(uint64_t until_us);
  uint64_t now_us() const;
  bool executing() const;  // a command is in flight
  void set_event_sink(std::function<void(const nlohmann::json&)> sink);

  // The physics behind the node; each throws std::logic_error for the other robot.
  const MegaModel& mega_model() const;
  BratModel& brat_model();  // non-const: truth() is read, accel noise drawn
  double physics_dt_s() const;
  // The BRAT only: stands the simulated robot back up, at rest, with every servo at neutral (the
  // node and the link carry on). Call between commands. std::logic_error for the Mega, whose
  // suspended robot never needs it.
  void reset_world(uint64_t seed);
  double sim_time_s() const;
  const EmuOptions& options() const { return options_; }
  // Physics steps taken since construction (for the bench).
  uint64_t physics_steps() const;

  static constexpr double kMaxLockstepCommandS = 60.0;  // a command that never ends is a bug
  static constexpr double kMaxRealtimeCatchUpS = 0.5;   // a stalled caller does not spiral

 private:
  struct Impl;
  void emit(nlohmann::json event);
  void poll_node();
  void run_command_lockstep();

  EmuOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gaitlab::sim
