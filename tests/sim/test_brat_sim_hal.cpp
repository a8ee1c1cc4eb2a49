// The in-process BRAT: its joints go through brat-node's own Ssc32Driver, byte for byte, to the
// emulated SSC-32, and the servos get the pulses the controller puts out.
#include <catch2/catch.hpp>

#include <cmath>

#include "sim/emu/brat_sim_hal.hpp"
#include "sim/emu/emulator.hpp"

using gaitlab::sim::BratModel;
using gaitlab::sim::BratSimHal;

namespace {

struct Rig {
  BratModel model;
  BratSimHal hal{model, gaitlab::sim::brat_default_limits()};

  double run_until_idle() {
    const double t0 = model.time_s();
    while (hal.joints_busy() && model.time_s() - t0 < 5.0) hal.step_physics();
    return model.time_s() - t0;
  }
};

}  // namespace

TEST_CASE("an in-process BRAT move is one group-move line, Q while it runs and QP to read back") {
  Rig r;
  const uint64_t lines0 = r.hal.controller().lines_executed();
  const int16_t targets[6] = {1623, 1500, 1400, 1500, 1500, 1700};
  r.hal.joints_move(targets, 6, 100);
  CHECK(r.hal.controller().lines_executed() == lines0 + 1);
  CHECK(r.hal.joints_busy());
  CHECK(r.hal.controller().lines_executed() == lines0 + 2);
  // The controller's T: the move ends within a physics step of 100 ms.
  CHECK(r.run_until_idle() == Approx(0.1).margin(r.model.dt_s() + 1e-9));
  int16_t positions[6];
  r.hal.joints_read(positions, 6);
  CHECK(positions[0] == 1620);  // QP answers pulse / 10: brat-node's resolution on the real robot
  CHECK(positions[2] == 1400);
  CHECK(positions[5] == 1700);
  CHECK(r.model.targets()[0] == Approx(BratModel::pulse_to_rad(1623)));
}

TEST_CASE("an in-process BRAT stop holds every servo at the pulse QP reads, as brat-node does") {
  Rig r;
  const int16_t targets[6] = {2000, 1000, 1500, 1500, 1500, 1500};
  r.hal.joints_move(targets, 6, 1000);
  for (int i = 0; i < static_cast<int>(std::lround(0.333 / r.model.dt_s())); ++i) r.hal.step_physics();
  REQUIRE(r.hal.joints_busy());
  r.hal.joints_stop();
  CHECK_FALSE(r.hal.joints_busy());
  for (int ch : {0, 1}) {
    const double pulse = r.hal.controller().pulse_us(ch);
    CHECK(std::fmod(pulse, 10.0) == 0.0);
    CHECK(pulse != Approx(1500).margin(100));  // stopped part-way, not at the start or the end
    CHECK(pulse != Approx(targets[ch]).margin(100));
  }
  r.hal.step_physics();
  CHECK(r.model.targets()[0] == Approx(BratModel::pulse_to_rad(r.hal.controller().pulse_us(0))));
}
