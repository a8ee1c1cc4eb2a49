#pragma once
// The BRAT emulated at the device level (docs/brat.md): the SSC-32's command set on bytes and the
// MPU6050's register file, over the BRAT model, in real time. gaitlab-emu puts the SSC-32 on a pty
// and the MPU6050 on the I2C socket, so the real brat-node binary runs against it unchanged. The
// rig reverses the wiring (channel, offset, direction from brat.json) so the model's servos receive
// exactly the logical pulses brat-node meant.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/pi/brat_config.hpp"
#include "sim/brat/brat_model.hpp"
#include "sim/devices/mpu6050_registers.hpp"
#include "sim/devices/ssc32_emulator.hpp"

namespace gaitlab::sim {

// docs/brat.md "Ground truth" as one JSON object (the --truth stream, and hostd's simulated tasks).
nlohmann::json truth_json(const BratTruth& t);

class BratRig {
 public:
  // wiring: brat.json's joints in protocol order (pi::default_brat_config() or a loaded file).
  BratRig(std::vector<pi::JointConfig> wiring, uint64_t seed);

  // SSC-32 bytes from brat-node, and its replies.
  void receive_ssc32(const uint8_t* data, size_t len);
  std::vector<uint8_t> take_ssc32_output();
  Mpu6050Registers& mpu6050() { return mpu_; }
  // Failure injection on the SSC-32's replies (Ssc32Emulator::set_reply_fault).
  void set_ssc32_reply_fault(Ssc32ReplyFault fault) { ssc32_.set_reply_fault(fault); }
  Ssc32ReplyFault ssc32_reply_fault() const { return ssc32_.reply_fault(); }

  // Physics and the controller follow the wall clock: owes floor(elapsed / dt) steps (a stall of
  // more than 0.5 s is not caught up, so a paused process does not spiral) and takes at most 5 ms
  // of them per call, so that a catch-up after a stall never keeps the devices from answering
  // brat-node for longer than that. Returns whether steps are still owed.
  bool advance(double wall_elapsed_s);

  // The logical pulse of joint j as brat-node meant it (the wiring undone); 0 before any pulse.
  double logical_pulse_us(int joint) const;
  BratTruth truth() const { return model_.truth(); }
  double sim_time_s() const { return model_.time_s(); }

 private:
  void step();

  std::vector<pi::JointConfig> wiring_;
  BratModel model_;
  Ssc32Emulator ssc32_;
  Mpu6050Registers mpu_;
  double debt_s_ = 0.0;
};

}  // namespace gaitlab::sim
