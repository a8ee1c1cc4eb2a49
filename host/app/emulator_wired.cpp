// The emulator-backed pieces that do not have a file of their own; built with
// GAITLAB_HOSTD_EMULATOR=ON together with tasks.cpp and inprocess_transport.cpp. Its counterpart
// without ODE is emulator_absent.cpp.
#include <numbers>

#include "host/app/brat_backends.hpp"
#include "host/app/emulator_support.hpp"
#include "sim/emu/emulator.hpp"

namespace gaitlab::host {

void require_emulator(const std::string& request, const std::string& instead) {
  (void)request;
  (void)instead;
}

double mega_truth_tilt_deg(EmulatorAccess& emulator) {
  double tilt = 0.0;
  emulator.with([&](sim::Emulator& e) { tilt = e.mega_model().tilt_rad() * 180.0 / std::numbers::pi; });
  return tilt;
}

WalkTruth EmulatorWalkOracle::truth() {
  WalkTruth t;
  emulator_.with([&](sim::Emulator& e) {
    const sim::BratTruth bt = e.brat_model().truth();
    t.distance = bt.distance;
    t.fallen = bt.fallen;
  });
  return t;
}

void EmulatorWalkOracle::reset_world(uint64_t seed) {
  emulator_.with([&](sim::Emulator& e) { e.reset_world(seed); });
}

}  // namespace gaitlab::host
