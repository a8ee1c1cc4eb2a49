// Mega 2560 firmware entry: the node core from firmware/core on the ATmega2560 backend.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

#include "firmware/core/node.hpp"
#include "firmware/mega/adxl345.hpp"
#include "firmware/mega/avr_board.hpp"
#include "firmware/mega/board_info.hpp"
#include "firmware/mega/board_pins.hpp"
#include "firmware/mega/twi_master.hpp"

namespace {

// MCUSR as it was at reset (PORF/EXTRF/BORF/WDRF), reported in CAPABILITIES. In .noinit so the C
// runtime's .bss clearing, which runs after .init3, does not wipe it.
uint8_t g_reset_cause __attribute__((section(".noinit")));

}  // namespace

// Runs from .init3, before .bss/.data are set up and before any constructor. After a watchdog reset
// WDRF keeps the watchdog enabled at its shortest timeout (about 15 ms); unless the firmware clears
// WDRF and disables it at once, it resets again during start-up and loops for ever. Older Mega
// stk500v2 bootloaders make this worse: they do not clear the watchdog themselves, so a watchdog
// reset could leave the board looping in the bootloader (firmware/mega/README.md, "Watchdog").
extern "C" void gaitlab_early_reset_cause() __attribute__((naked, used, section(".init3")));
extern "C" void gaitlab_early_reset_cause() {
  g_reset_cause = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

namespace {

namespace mega = gaitlab::mega;
namespace node = gaitlab::node;
namespace proto = gaitlab::proto;

mega::AvrTwiPort g_twi_port;
mega::TwiMaster g_twi(g_twi_port);
mega::Adxl345 g_accel(g_twi, mega::kAdxl345Address);
mega::MegaHal g_hal(g_accel);

}  // namespace

int main() {
  mega::board_init();
  sei();
  g_twi.begin();
  if (g_accel.init() != mega::AccelStatus::Ok) {
    // Not fatal: CAPABILITIES still names the ADXL345, samples carry the sensor-fault flag, and
    // the sensor guard raises SensorMissing once a session starts.
  }

  static node::Node node_core(g_hal, mega::mega_board_info(g_reset_cause));

  wdt_enable(WDTO_250MS);
  uint16_t last_ticks = mega::board_step_ticks();
  for (;;) {
    node_core.poll();
    g_hal.sensor_guard().service(node_core);
    mega::board_write_leds(g_hal.leds().bits(node_core.state(), mega::board_micros() / 1000));
    // Healthy = this loop came round and the step ISR is still ticking (it owns the coils). A
    // wedged loop or a dead timer stops the resets and the watchdog restarts the board.
    const uint16_t ticks = mega::board_step_ticks();
    if (ticks != last_ticks) {
      last_ticks = ticks;
      wdt_reset();
    }
  }
}
