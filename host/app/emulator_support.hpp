#pragma once
// Whether this hostd has the emulator (ODE) inside. The Pi build has no ODE (CMake option
// GAITLAB_HOSTD_EMULATOR, forced OFF there): it links emulator_absent.cpp instead of the
// emulator-backed sources, so everything that works over a real link stays in and every request
// for the emulator fails with one clear message instead of a missing symbol or a missing program.
#include <string>

namespace gaitlab::host {

constexpr const char* kRunOnWorkstation = "run it on a workstation build";
constexpr const char* kGivePortOrWorkstation =
    "give --port with the robot's link (e.g. brat-node's tcp://127.0.0.1:5760), or run it on a workstation build";

// Throws ConfigError (hostd exits 2): "<request> needs the emulator, and this hostd was built without
// it (the Pi build); <instead>". Returns at once in a build with the emulator.
void require_emulator(const std::string& request, const std::string& instead = kRunOnWorkstation);

class EmulatorAccess;
// Ground truth from the emulated Mega: the body's tilt from the world vertical, in degrees (what the
// accelerometer estimates, without the legs' jerks). Only reachable with an in-process emulator.
double mega_truth_tilt_deg(EmulatorAccess& emulator);

}  // namespace gaitlab::host
