#include "sim/avr/avr_board.hpp"

extern "C" {
#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>
#include <simavr/sim_interrupts.h>
}

#include <algorithm>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "common/frame.hpp"
#include "firmware/mega/board_pins.hpp"
#include "sim/avr/elf_file.hpp"
#include "sim/avr/uart_line.hpp"

namespace gaitlab::sim {
namespace {

namespace pins = gaitlab::mega;
namespace proto = gaitlab::proto;

// Slower than 200 half-steps/s (the firmware's start rate) counts as standing still.
constexpr uint64_t kMovingWindowCycles = 5 * 16000;

constexpr char kPortLetters[] = {'A', 'B', 'C', 'D', 'E', 'G', 'L'};
constexpr int kPortCount = sizeof kPortLetters;

// ADXL345 register map (datasheet Rev. G, table 19).
constexpr uint8_t kRegDevId = 0x00;
constexpr uint8_t kRegBwRate = 0x2C;
constexpr uint8_t kRegPowerCtl = 0x2D;
constexpr uint8_t kRegDataFormat = 0x31;
constexpr uint8_t kRegDataX0 = 0x32;
constexpr uint8_t kRegDataZ1 = 0x37;
constexpr uint8_t kPowerCtlMeasure = 0x08;
constexpr uint8_t kDataFormatFullRes = 0x08;

// The ATmega2560's TWI registers (data addresses, datasheet "Register Summary") and status codes
// (datasheet tables 24-3 and 24-4).
constexpr avr_io_addr_t kTwbrAddress = 0xB8;
constexpr avr_io_addr_t kTwsrAddress = 0xB9;
constexpr avr_io_addr_t kTwdrAddress = 0xBB;
constexpr avr_io_addr_t kTwcrAddress = 0xBC;
constexpr uint8_t kTwint = 0x80, kTwea = 0x40, kTwsta = 0x20, kTwsto = 0x10, kTwen = 0x04;
constexpr uint8_t kTwiVector = 39;  // TWI_vect (datasheet table 14-1)
constexpr uint8_t kTwiStart = 0x08, kTwiRepStart = 0x10;
constexpr uint8_t kTwiMtxAdrAck = 0x18, kTwiMtxAdrNack = 0x20, kTwiMtxDataAck = 0x28, kTwiMtxDataNack = 0x30;
constexpr uint8_t kTwiMrxAdrAck = 0x40, kTwiMrxAdrNack = 0x48, kTwiMrxDataAck = 0x50, kTwiMrxDataNack = 0x58;
constexpr uint8_t kTwiNoState = 0xF8;

// MCUSR (data address 0x54) and its watchdog reset flag (datasheet §12.5.1).
constexpr avr_io_addr_t kMcusrAddress = 0x54;
constexpr uint8_t kWdrf = 1 << 3;
constexpr uint64_t kRxLostEventCycles = 16000000 / 10;

// simavr's default sleep callback usleeps in real time; the harness paces itself instead.
void no_sleep(avr_t*, avr_cycle_count_t) {}

}  // namespace

struct AvrBoard::Sim {
  avr_t* avr = nullptr;
  std::unique_ptr<UartRxLine> rx_line;
  avr_int_vector_t* twi_vector = nullptr;
  void (*mcu_reset)(avr_t*) = nullptr;  // the core's own reset work, chained by Hooks::reset
};

struct AvrBoard::Observers {
  proto::FrameReceiver from_firmware;
  proto::FrameReceiver from_host;
};

struct AvrBoard::Hooks {
  static void uart_out(avr_irq_t*, uint32_t value, void* p) {
    static_cast<AvrBoard*>(p)->on_uart_out(static_cast<uint8_t>(value));
  }
  // avr_reset calls this (the watchdog's reset reaches it too); custom.data is free while no
  // custom init/deinit is set.
  static void reset(avr_t* avr) {
    auto* board = static_cast<AvrBoard*>(avr->custom.data);
    board->sim_->mcu_reset(avr);
    board->core_reset_ = true;
  }
  static void twcr_write(avr_t*, avr_io_addr_t, uint8_t v, void* p) { static_cast<AvrBoard*>(p)->on_twcr(v); }
  static void twdr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void*) { avr->data[addr] = v; }
  static uint8_t plain_read(avr_t* avr, avr_io_addr_t addr, void*) { return avr->data[addr]; }
  static void twsr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void*) {
    avr->data[addr] = static_cast<uint8_t>((avr->data[addr] & 0xF8) | (v & 0x03));  // only TWPS
  }
  static avr_cycle_count_t twi_done(avr_t*, avr_cycle_count_t, void* p) {
    static_cast<AvrBoard*>(p)->on_twi_done();
    return 0;
  }
  static void probe(avr_irq_t*, uint32_t value, void* p) { static_cast<AvrBoard*>(p)->on_probe(value != 0); }
  template <int kPort>
  static void port(avr_irq_t*, uint32_t value, void* p) {
    static_cast<AvrBoard*>(p)->on_port(kPort, static_cast<uint8_t>(value));
  }
};

AvrBoard::AvrBoard(const AvrSimOptions& options)
    : options_(options), sim_(std::make_unique<Sim>()), obs_(std::make_unique<Observers>()) {
  check_avr_elf(options_.elf_path);
  elf_firmware_t fw;
  std::memset(&fw, 0, sizeof fw);
  // simavr's loader prints "Loaded N .text" on stdout, which carries our JSON events: send it to
  // stderr for the duration.
  std::fflush(stdout);
  const int saved_stdout = dup(STDOUT_FILENO);
  dup2(STDERR_FILENO, STDOUT_FILENO);
  const auto restore_stdout = [&] {
    std::fflush(stdout);
    dup2(saved_stdout, STDOUT_FILENO);
    close(saved_stdout);
  };
  if (elf_read_firmware(options_.elf_path.c_str(), &fw) != 0) {
    restore_stdout();
    throw std::runtime_error("cannot read ELF '" + options_.elf_path + "'");
  }
  avr_t* avr = avr_make_mcu_by_name("atmega2560");
  if (avr == nullptr) {
    restore_stdout();
    throw std::runtime_error("simavr has no atmega2560 core");
  }
  avr_init(avr);
  avr->log = 1;  // errors only: the firmware's register traffic is not news
  fw.frequency = kClockHz;  // the board's crystal, whatever the ELF's .mmcu section says
  avr_load_firmware(avr, &fw);
  restore_stdout();
  if (fw.mmcu[0] != '\0' && std::strcmp(fw.mmcu, "atmega2560") != 0) {
    throw std::runtime_error("firmware '" + options_.elf_path + "' is built for " + fw.mmcu + ", not the atmega2560");
  }
  avr->frequency = kClockHz;
  avr->sleep = no_sleep;
  sim_->avr = avr;

  sim_->mcu_reset = avr->reset;
  avr->custom.data = this;
  avr->reset = Hooks::reset;

  // USART0: the receiver is the silicon's (uart_line.hpp); simavr's uart_pty part is not used.
  sim_->rx_line = std::make_unique<UartRxLine>(avr, '0');
  sim_->rx_line->set_tap([this](uint8_t b, uint64_t cycle) {
    if (byte_tap_) byte_tap_(true, b, cycle);
  });
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), Hooks::uart_out, this);
  // simavr echoes input to stdout unless told otherwise; stdout carries our JSON events.
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);

  // TWI: simavr 1.6's master reports the wrong status after SLA+W and a data byte and leaves TWINT
  // set when the firmware writes 1 to it, so a driver that follows the datasheet fails on it. The
  // harness takes the four TWI registers over and models the master itself (on_twcr), with the
  // ADXL345 as the only slave on the bus; simavr's TWI vector still delivers the interrupt.
  for (int i = 0; i < avr->interrupts.vector_count; ++i) {
    if (avr->interrupts.vector[i] != nullptr && avr->interrupts.vector[i]->vector == kTwiVector) {
      sim_->twi_vector = avr->interrupts.vector[i];
    }
  }
  if (sim_->twi_vector == nullptr) throw std::runtime_error("simavr's atmega2560 core has no TWI vector");
  sim_->twi_vector->raise_sticky = 1;  // TWINT stays set through the ISR until software clears it
  const auto take_over = [&](avr_io_addr_t addr, avr_io_write_t w, avr_io_read_t r) {
    auto& io = avr->io[AVR_DATA_TO_IO(addr)];
    io.w.c = w;
    io.w.param = this;
    io.r.c = r;
    io.r.param = this;
  };
  take_over(kTwcrAddress, Hooks::twcr_write, Hooks::plain_read);
  take_over(kTwdrAddress, Hooks::twdr_write, Hooks::plain_read);
  take_over(kTwsrAddress, Hooks::twsr_write, Hooks::plain_read);
  avr->data[kTwsrAddress] = kTwiNoState;
  avr->data[kTwdrAddress] = 0xFF;
  adxl_regs_[kRegDevId] = 0xE5;
  adxl_regs_[kRegBwRate] = 0x0A;  // reset values (table 19)

  // Port pins: every port the pin map names, decoded by on_port.
  using PortHook = void (*)(avr_irq_t*, uint32_t, void*);
  static constexpr PortHook kPortHooks[kPortCount] = {Hooks::port<0>, Hooks::port<1>, Hooks::port<2>, Hooks::port<3>,
                                                      Hooks::port<4>, Hooks::port<5>, Hooks::port<6>};
  for (int p = 0; p < kPortCount; ++p) {
    avr_irq_t* irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(kPortLetters[p]), IOPORT_IRQ_PIN_ALL);
    if (irq != nullptr) avr_irq_register_notify(irq, kPortHooks[p], this);
  }
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN0 + pins::kIsrProbeBit),
                          Hooks::probe, this);

  model_ = std::make_unique<MegaModel>(MegaParams{}, options_.seed);
  next_physics_cycle_ = static_cast<uint64_t>(kPhysicsPeriodS * kClockHz);
}

AvrBoard::~AvrBoard() {
  if (sim_->avr != nullptr) {
    avr_terminate(sim_->avr);
    free(sim_->avr);
  }
}

void AvrBoard::set_event_sink(std::function<void(const nlohmann::json&)> sink) { sink_ = std::move(sink); }

double AvrBoard::sim_time_s() const { return static_cast<double>(sim_->avr->cycle) / kClockHz; }
uint64_t AvrBoard::cycles() const { return sim_->avr->cycle; }

bool AvrBoard::coils_energised() const {
  return std::any_of(std::begin(joints_), std::end(joints_), [](const JointDecoder& j) { return j.pattern != 0; });
}

void AvrBoard::emit(nlohmann::json event) {
  event["sim_time_s"] = sim_time_s();
  if (sink_) sink_(event);
}

void AvrBoard::receive_from_host(const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; ++i) {
    // Frames are timed as they leave the host; a frame the UART delivers later was still "heard"
    // by the wire at this moment, which is what the 300 ms budget measures from.
    if (obs_->from_host.push(data[i])) last_host_frame_cycle_ = cycles();
  }
  sim_->rx_line->send(data, len);
}

size_t AvrBoard::rx_backlog() const { return sim_->rx_line->backlog(); }
uint64_t AvrBoard::rx_bytes_lost() const { return sim_->rx_line->lost_overrun(); }
uint64_t AvrBoard::rx_bytes_ignored() const { return sim_->rx_line->lost_disabled(); }
uint64_t AvrBoard::rx_bytes_delivered() const { return sim_->rx_line->delivered(); }
void AvrBoard::set_byte_tap(std::function<void(bool, uint8_t, uint64_t)> tap) { byte_tap_ = std::move(tap); }
uint8_t AvrBoard::data_byte(uint16_t address) const {
  if (address > sim_->avr->ramend) {
    throw std::out_of_range("data address " + std::to_string(address) + " is past RAMEND " + std::to_string(sim_->avr->ramend));
  }
  return sim_->avr->data[address];
}
void AvrBoard::count_pc(uint32_t byte_address) {
  probe_pc_ = byte_address;
  pc_hits_ = 0;
}

size_t AvrBoard::take_for_host(uint8_t* out, size_t cap) {
  const size_t n = std::min(cap, to_host_.size());
  std::copy_n(to_host_.begin(), n, out);
  to_host_.erase(to_host_.begin(), to_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

bool AvrBoard::run_for(double sim_s) {
  avr_t* avr = sim_->avr;
  const uint64_t end = avr->cycle + static_cast<uint64_t>(sim_s * kClockHz);
  while (running_ && avr->cycle < end) {
    const uint64_t stop = std::min(end, next_physics_cycle_);
    while (avr->cycle < stop) {
      const avr_flashaddr_t pc = avr->pc;
      const uint64_t cycle = avr->cycle;
      const int state = avr_run(avr);
      if (pc_profile_ != nullptr && (pc >> 1) < pc_profile_->size()) (*pc_profile_)[pc >> 1] += avr->cycle - cycle;
      if (state == cpu_Done || state == cpu_Crashed) {
        running_ = false;
        note_reset(state == cpu_Done ? "halted" : "crash");
        return false;
      }
      if (avr->pc == probe_pc_) ++pc_hits_;
      if (core_reset_) {
        on_core_reset();
      } else if (avr->pc == 0) {
        note_reset("jump_to_0");  // at the reset vector, yet no reset ran: registers keep their values
      }
    }
    if (avr->cycle >= next_physics_cycle_) {
      // A joint stepped within the last few ms is moving: the 28BYJ-48 then has its moving torque.
      for (int j = 0; j < MegaModel::kJoints; ++j) {
        const JointDecoder& d = joints_[j];
        const bool moving = d.stepped && avr->cycle - d.last_step_cycle < kMovingWindowCycles;
        model_->set_coil_state(j, d.half_steps, d.pattern != 0, moving);
      }
      model_->step();
      next_physics_cycle_ += static_cast<uint64_t>(kPhysicsPeriodS * kClockHz);
      check_link_timeout();
      const uint64_t lost = rx_bytes_lost();
      if (lost != reported_rx_lost_ && avr->cycle - last_rx_lost_event_cycle_ >= kRxLostEventCycles) {
        reported_rx_lost_ = lost;
        last_rx_lost_event_cycle_ = avr->cycle;
        emit({{"event", "rx_lost"}, {"count", lost}});
      }
    }
  }
  return running_;
}

void AvrBoard::note_reset(const char* cause) {
  ++resets_;
  seen_heartbeat_ = false;  // the uptime starts again; that is not a second reset
  emit({{"event", "reset"}, {"cause", cause}, {"pc", sim_->avr->pc}});
}

// avr_reset cleared the I/O registers and cancelled every cycle timer: the peripherals the harness
// models start again as the silicon's do, the ADXL345 (another chip) keeps its registers, and the
// tri-stated coil pins leave the ULN2003A inputs low.
void AvrBoard::on_core_reset() {
  core_reset_ = false;
  avr_t* avr = sim_->avr;
  note_reset((avr->data[kMcusrAddress] & kWdrf) ? "watchdog" : "external");
  sim_->rx_line->on_reset();
  avr->data[kTwsrAddress] = kTwiNoState;
  avr->data[kTwdrAddress] = 0xFF;
  twi_phase_ = twi_pending_ = TwiPhase::Idle;
  twi_expect_reg_ = false;
  for (int j = 0; j < MegaModel::kJoints; ++j) {
    if (joints_[j].pattern != 0) decode_joint(j, 0);
    joints_[j].resync = joints_[j].phase >= 0;
  }
}

void AvrBoard::on_uart_out(uint8_t byte) {
  to_host_.push_back(byte);
  if (byte_tap_) byte_tap_(false, byte, cycles());
  if (obs_->from_firmware.push(byte)) on_firmware_frame(obs_->from_firmware.frame());
}

void AvrBoard::on_port(int port_index, uint8_t value) {
  for (int j = 0; j < MegaModel::kJoints; ++j) {
    const pins::CoilPins& c = pins::kCoilPins[j];
    if (static_cast<int>(c.port) != port_index) continue;
    const uint8_t pattern = static_cast<uint8_t>((value >> c.first_bit) & 0x0F);
    if (pattern != joints_[j].pattern) decode_joint(j, pattern);
  }
}

void AvrBoard::decode_joint(int joint, uint8_t pattern) {
  JointDecoder& d = joints_[joint];
  const uint8_t before = d.pattern;
  d.pattern = pattern;
  if (pattern == 0) {
    if (!coils_energised()) {
      last_coil_low_cycle_ = cycles();
      check_link_timeout();
    }
  } else {
    const int phase = Stepper28byj48::phase_of(pattern);
    if (phase < 0) {
      // Not a half-step pattern at all (two opposite coils, three coils...): the rotor's position
      // is undefined, so it keeps the last valid one.
      ++bad_sequences_;
      emit({{"event", "bad_sequence"}, {"joint", joint}, {"from", before}, {"to", pattern}});
    } else if (d.phase < 0) {
      d.phase = phase;  // first energisation: the firmware's phase 0 is its position 0
      d.half_steps = phase;
    } else if (d.resync) {
      // The first pattern after a reset pulls the rotor to the nearest of its positions.
      const int delta = ((phase - d.phase) % 8 + 8) % 8;
      d.half_steps += delta <= 4 ? delta : delta - 8;
      d.phase = phase;
      d.resync = false;
    } else {
      const int delta = ((phase - d.phase) % 8 + 8) % 8;  // 1 forward, 7 backward, 0 re-energised
      if (delta == 1 || delta == 7) {
        d.half_steps += delta == 1 ? 1 : -1;
        ++half_steps_decoded_;
        const uint64_t now = cycles();
        if (d.stepped) {
          const double rate = static_cast<double>(kClockHz) / static_cast<double>(std::max<uint64_t>(now - d.last_step_cycle, 1));
          if (rate > options_.max_half_steps_per_s) {
            ++rate_violations_;
            // One event per joint per 100 ms keeps a runaway firmware from flooding stdout.
            if (last_rate_event_cycle_[joint] == 0 || now - last_rate_event_cycle_[joint] > kClockHz / 10) {
              last_rate_event_cycle_[joint] = now;
              emit({{"event", "rate_exceeded"}, {"joint", joint}, {"half_steps_per_s", rate},
                    {"limit", options_.max_half_steps_per_s}});
            }
          }
        }
        d.stepped = true;
        d.last_step_cycle = now;
      } else if (delta != 0) {
        ++bad_sequences_;
        emit({{"event", "bad_sequence"}, {"joint", joint}, {"from", before}, {"to", pattern}});
      }
      d.phase = phase;
    }
  }
  model_->set_coil_state(joint, d.half_steps, pattern != 0, d.stepped && cycles() == d.last_step_cycle);
}

void AvrBoard::on_probe(bool high) {
  if (high == probe_high_) return;
  probe_high_ = high;
  if (high) {
    probe_rise_cycle_ = cycles();
    return;
  }
  const uint64_t width = cycles() - probe_rise_cycle_;
  ++isr_.count;
  isr_.total_cycles += width;
  isr_.worst_cycles = std::max(isr_.worst_cycles, width);
}

uint8_t AvrBoard::accel_register(uint8_t reg) {
  reg &= 0x3F;
  if (reg < kRegDataX0 || reg > kRegDataZ1) return adxl_regs_[reg];
  if ((adxl_regs_[kRegPowerCtl] & kPowerCtlMeasure) == 0) return 0;  // standby: no conversions
  const int axis = (reg - kRegDataX0) / 2;
  const uint16_t v = static_cast<uint16_t>(latched_[axis]);
  return (reg - kRegDataX0) % 2 == 0 ? static_cast<uint8_t>(v & 0xFF) : static_cast<uint8_t>(v >> 8);
}

// The TWI master as the datasheet (§24.6, §24.9.2) describes it: writing TWINT = 1 clears TWINT
// and starts the action TWSTA / TWSTO / TWDR ask for; the hardware sets TWINT and TWSR when the
// action is done, one bit time for a START, nine (8 data + ACK) for a byte.
void AvrBoard::on_twcr(uint8_t v) {
  avr_t* avr = sim_->avr;
  uint8_t& twcr = avr->data[kTwcrAddress];
  twcr = static_cast<uint8_t>((v & ~kTwint) | (twcr & kTwint));
  if ((v & kTwen) == 0) {
    twi_phase_ = TwiPhase::Idle;
    twi_pending_ = TwiPhase::Idle;
    avr_clear_interrupt(avr, sim_->twi_vector);
    twcr &= static_cast<uint8_t>(~kTwint);
    avr->data[kTwsrAddress] = static_cast<uint8_t>((avr->data[kTwsrAddress] & 0x03) | kTwiNoState);
    return;
  }
  if ((v & kTwint) == 0) return;
  avr_clear_interrupt(avr, sim_->twi_vector);
  twcr &= static_cast<uint8_t>(~kTwint);  // a sticky vector's flag is left to software: this is it
  const uint8_t twbr = avr->data[kTwbrAddress];
  const int twps = avr->data[kTwsrAddress] & 0x03;
  const uint64_t bit_cycles = 16 + 2ull * twbr * (1ull << (2 * twps));
  if (v & kTwsto) {
    if (twi_phase_ != TwiPhase::Idle) twi_stop();
    twi_phase_ = TwiPhase::Idle;
    twcr &= static_cast<uint8_t>(~kTwsto);  // the hardware clears TWSTO once the STOP is on the bus
    avr->data[kTwsrAddress] = static_cast<uint8_t>((avr->data[kTwsrAddress] & 0x03) | kTwiNoState);
    if ((v & kTwsta) == 0) return;
  }
  uint64_t delay = 9 * bit_cycles;
  uint8_t status = kTwiNoState;
  if (v & kTwsta) {
    status = twi_phase_ == TwiPhase::Idle ? kTwiStart : kTwiRepStart;
    twi_pending_ = TwiPhase::Started;
    delay = bit_cycles;
  } else if (twi_phase_ == TwiPhase::Started) {
    const uint8_t sla = avr->data[kTwdrAddress];
    const bool ack = twi_start(sla);
    const bool read = (sla & 1) != 0;
    status = read ? (ack ? kTwiMrxAdrAck : kTwiMrxAdrNack) : (ack ? kTwiMtxAdrAck : kTwiMtxAdrNack);
    twi_pending_ = !ack ? TwiPhase::Nacked : read ? TwiPhase::Receiving : TwiPhase::Transmitting;
  } else if (twi_phase_ == TwiPhase::Transmitting) {
    twi_write(avr->data[kTwdrAddress]);
    status = kTwiMtxDataAck;
    twi_pending_ = TwiPhase::Transmitting;
  } else if (twi_phase_ == TwiPhase::Receiving) {
    twi_rx_byte_ = twi_read();
    status = (v & kTwea) ? kTwiMrxDataAck : kTwiMrxDataNack;
    twi_pending_ = (v & kTwea) ? TwiPhase::Receiving : TwiPhase::Nacked;
  } else {
    return;  // nothing to do (e.g. TWINT cleared after a NACK without STOP)
  }
  twi_status_ = status;
  avr_cycle_timer_register(avr, delay, Hooks::twi_done, this);
}

void AvrBoard::on_twi_done() {
  avr_t* avr = sim_->avr;
  if (twi_status_ == kTwiMrxDataAck || twi_status_ == kTwiMrxDataNack) avr->data[kTwdrAddress] = twi_rx_byte_;
  avr->data[kTwsrAddress] = static_cast<uint8_t>((avr->data[kTwsrAddress] & 0x03) | twi_status_);
  twi_phase_ = twi_pending_;
  avr_raise_interrupt(avr, sim_->twi_vector);  // sets TWINT; runs the ISR if TWIE and I are set
}

// The ADXL345 as the slave (datasheet Rev. G, "I2C"): the first byte written after SLA+W is the
// register address, further bytes and reads auto-increment it; the data registers are latched at
// the start of a read so a 6-byte burst is one coherent sample.
bool AvrBoard::twi_start(uint8_t sla) {
  if (!options_.accel_present || (sla >> 1) != pins::kAdxl345Address) return false;
  if ((sla & 1) == 0) {
    twi_expect_reg_ = true;
    return true;
  }
  int16_t raw[3];
  model_->accel_raw_at(raw, model_->step_count());
  const uint8_t fmt = adxl_regs_[kRegDataFormat];
  const int range = fmt & 0x03;  // +/-2, 4, 8, 16 g
  for (int i = 0; i < 3; ++i) {
    int32_t v = raw[i];
    // Full resolution keeps 3.9 mg/LSB and widens the word; 10-bit mode scales by the range.
    const int32_t limit = (fmt & kDataFormatFullRes) ? (512 << range) : 512;
    if (!(fmt & kDataFormatFullRes)) v >>= range;
    latched_[i] = static_cast<int16_t>(std::clamp(v, -limit, limit - 1));
  }
  return true;
}

void AvrBoard::twi_write(uint8_t byte) {
  if (twi_expect_reg_) {
    twi_reg_ = byte & 0x3F;
    twi_expect_reg_ = false;
    return;
  }
  // DEVID and the data registers are read-only.
  if (twi_reg_ != kRegDevId && (twi_reg_ < kRegDataX0 || twi_reg_ > kRegDataZ1)) adxl_regs_[twi_reg_] = byte;
  twi_reg_ = static_cast<uint8_t>((twi_reg_ + 1) & 0x3F);
}

uint8_t AvrBoard::twi_read() {
  const uint8_t v = accel_register(twi_reg_);
  twi_reg_ = static_cast<uint8_t>((twi_reg_ + 1) & 0x3F);
  return v;
}

void AvrBoard::twi_stop() { twi_expect_reg_ = false; }

}  // namespace gaitlab::sim
