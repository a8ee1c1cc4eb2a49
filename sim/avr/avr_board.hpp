#pragma once
// Hardware in the loop: the real Mega firmware ELF on simavr's ATmega2560 at 16 MHz, wired to the
// same ODE Mega model as gaitlab-emu. The harness only sees what a logic analyser on the real board
// would: USART0 bytes, the TWI bus (it plays the ADXL345) and the port pins (coils, LEDs, the ISR
// probe). Everything it reports is derived from those.
//
// Time. The AVR always runs (a real MCU never stops); run_for() advances it by simulated time, as
// fast as the host CPU allows, and steps the ODE model every 1 ms of simulated time with the rotor
// positions decoded from the coil pins.
//
// Events (the sink gets one JSON object each, all with "sim_time_s"), the same vocabulary as
// gaitlab-emu (sim/emu/emulator.hpp) plus the harness's own checks:
//   session {nonce}               the firmware sent CAPABILITIES
//   session_refused {host_version} the firmware sent a version/schema NACK to a HELLO
//   link_timeout {motors, silent_ms, coils_off_ms}   the firmware sent FAULT link_timeout; "motors"
//       is what the pins show (all coils low => "off"); coils_off_ms is the simulated time from the
//       last valid host frame to the last coil going low (0 when they were already off)
//   estop {reason}  estop_cleared  fault {code, detail}  bad_frame {count}  rx_overrun {count}
//   bad_sequence {joint, from, to}   a coil change that is not a half-step neighbour
//   rate_exceeded {joint, half_steps_per_s}   steps faster than the configured limit
//   reset {cause, pc}             the firmware stopped running its program: cause "watchdog" (the
//       watchdog reset the chip: WDRF), "jump_to_0" (the program jumped to the reset vector without
//       a reset, as a wild pointer or a smashed stack does), "uptime_went_back" (the HEARTBEAT
//       uptime fell with no reset seen), or "crash" / "halted" (simavr stopped the core: a jump
//       outside the program, or sleep with interrupts off). After crash and halted the core is
//       stopped and run_for() returns false.
//   rx_lost {count}               bytes the USART lost to overruns so far (the harness's count, at
//       most one event per 100 ms of simulated time; the firmware's own is rx_overrun)
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/frame.hpp"
#include "sim/mega/mega_model.hpp"

namespace gaitlab::sim {

struct AvrSimOptions {
  std::string elf_path;
  uint64_t seed = 1;
  bool accel_present = true;              // false: nobody answers at 0x53 (the firmware must FAULT)
  double max_half_steps_per_s = 1200.0;   // rate_exceeded above this (SPEC §6: ~1000 is reliable)
};

struct IsrStats {
  uint64_t count = 0;
  uint64_t worst_cycles = 0;
  uint64_t total_cycles = 0;
  double mean_cycles() const { return count ? static_cast<double>(total_cycles) / count : 0.0; }
};

class AvrBoard {
 public:
  static constexpr uint32_t kClockHz = 16000000;
  static constexpr double kPhysicsPeriodS = 0.001;

  // Throws std::runtime_error naming the ELF when it cannot be read or loaded.
  explicit AvrBoard(const AvrSimOptions& options);
  ~AvrBoard();
  AvrBoard(const AvrBoard&) = delete;
  AvrBoard& operator=(const AvrBoard&) = delete;

  // Bytes from the host onto the RX wire, at the line rate (uart_line.hpp): one per 640 cycles into
  // USART0's two-byte FIFO, where a byte the firmware does not read in time is lost (DOR0).
  void receive_from_host(const uint8_t* data, size_t len);
  size_t rx_backlog() const;          // bytes not yet on the wire
  uint64_t rx_bytes_lost() const;     // lost to overruns, as the silicon would
  uint64_t rx_bytes_ignored() const;  // arrived while the receiver was disabled (before start-up)
  uint64_t rx_bytes_delivered() const;
  // Every byte as it reaches the firmware's receive FIFO (to_board) or leaves its UDR0 (!to_board),
  // with the cycle it does: what a logic analyser on RX0/TX0 would log.
  void set_byte_tap(std::function<void(bool to_board, uint8_t byte, uint64_t cycle)> tap);
  // Counts the instructions fetched from `byte_address` (e.g. a function's entry): a profiler's
  // view of how often the firmware runs it.
  void count_pc(uint32_t byte_address);
  uint64_t pc_hits() const { return pc_hits_; }
  // While set, every instruction's cycles are added to (*profile)[pc / 2] (flash words); null stops.
  void set_pc_profile(std::vector<uint64_t>* profile) { pc_profile_ = profile; }
  // A byte of the data space (registers r0..r31 at 0..31, I/O, SRAM) as a debugger would read it,
  // without the side effects of a read by the CPU.
  uint8_t data_byte(uint16_t address) const;  // throws std::out_of_range past RAMEND
  size_t take_for_host(uint8_t* out, size_t cap);  // bytes the firmware transmitted
  // Runs the AVR (and the physics) for `sim_s` of simulated time. False once the core stopped.
  bool run_for(double sim_s);
  void set_event_sink(std::function<void(const nlohmann::json&)> sink);

  double sim_time_s() const;
  uint64_t cycles() const;
  bool running() const { return running_; }
  bool coils_energised() const;
  int32_t half_steps(int joint) const { return joints_[joint].half_steps; }
  uint64_t bad_sequences() const { return bad_sequences_; }
  uint64_t half_steps_decoded() const { return half_steps_decoded_; }  // valid steps, all joints
  uint64_t rate_violations() const { return rate_violations_; }
  const IsrStats& isr_stats() const { return isr_; }
  uint64_t sessions() const { return sessions_; }
  uint64_t resets() const { return resets_; }  // reset events so far
  const MegaModel& model() const { return *model_; }
  const AvrSimOptions& options() const { return options_; }

  // simavr's C callbacks land here (public so the trampolines in the .cpp can reach them).
  struct Hooks;

 private:
  struct JointDecoder {
    uint8_t pattern = 0;
    int phase = -1;  // index into the half-step sequence of the last energised pattern; -1 unknown
    int32_t half_steps = 0;
    uint64_t last_step_cycle = 0;
    bool stepped = false;
    bool resync = false;  // after a reset the rotor snaps to the nearest phase of the next pattern
  };

  void emit(nlohmann::json event);
  void on_uart_out(uint8_t byte);
  void on_port(int port_index, uint8_t value);
  void on_probe(bool high);
  void on_twcr(uint8_t value);
  void on_twi_done();
  bool twi_start(uint8_t sla);  // true: ACK
  void twi_write(uint8_t byte);
  uint8_t twi_read();
  void twi_stop();
  void decode_joint(int joint, uint8_t pattern);
  void on_firmware_frame(const proto::Frame& frame);  // avr_board_observers.cpp
  void check_link_timeout();
  void on_core_reset();
  void note_reset(const char* cause);
  uint8_t accel_register(uint8_t reg);

  AvrSimOptions options_;
  struct Sim;
  std::unique_ptr<Sim> sim_;
  std::unique_ptr<MegaModel> model_;
  std::function<void(const nlohmann::json&)> sink_;
  bool running_ = true;

  std::vector<uint8_t> to_host_;
  std::function<void(bool, uint8_t, uint64_t)> byte_tap_;
  uint32_t probe_pc_ = UINT32_MAX;
  uint64_t pc_hits_ = 0;
  std::vector<uint64_t>* pc_profile_ = nullptr;
  bool core_reset_ = false;  // avr_reset ran inside the last avr_run
  uint64_t reported_rx_lost_ = 0;
  uint64_t last_rx_lost_event_cycle_ = 0;

  JointDecoder joints_[MegaModel::kJoints];
  uint64_t bad_sequences_ = 0;
  uint64_t half_steps_decoded_ = 0;
  uint64_t rate_violations_ = 0;
  uint64_t last_rate_event_cycle_[MegaModel::kJoints] = {};
  uint64_t last_coil_low_cycle_ = 0;
  uint64_t next_physics_cycle_ = 0;

  IsrStats isr_;
  uint64_t probe_rise_cycle_ = 0;
  bool probe_high_ = false;

  // ADXL345 registers (datasheet Rev. G, table 19), the slave's and the TWI master's state.
  uint8_t adxl_regs_[64] = {};
  bool twi_expect_reg_ = false;
  enum class TwiPhase : uint8_t { Idle, Started, Transmitting, Receiving, Nacked };
  TwiPhase twi_phase_ = TwiPhase::Idle;
  TwiPhase twi_pending_ = TwiPhase::Idle;  // the phase once the action in flight completes
  uint8_t twi_status_ = 0;
  uint8_t twi_rx_byte_ = 0;
  uint8_t twi_reg_ = 0;
  int16_t latched_[3] = {};

  // Protocol observers: what the firmware said and when the host last said something valid.
  uint64_t last_host_frame_cycle_ = 0;
  uint64_t sessions_ = 0;
  uint16_t last_bad_frames_ = 0;
  bool seen_heartbeat_ = false;
  uint32_t last_uptime_ms_ = 0;
  uint64_t resets_ = 0;
  uint16_t last_rx_overruns_ = 0;
  uint8_t last_state_ = 0;
  bool link_timeout_pending_ = false;
  uint64_t link_timeout_cycle_ = 0;
  struct Observers;
  std::unique_ptr<Observers> obs_;
};

}  // namespace gaitlab::sim
