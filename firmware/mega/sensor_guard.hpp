#pragma once
// Re-probes the accelerometer whenever a host session starts and turns an absent or wrong sensor
// into a FAULT SensorMissing, so the host hears why instead of getting sensor-fault samples only.
// Runs from the main loop after Node::poll(), never from inside the node's own on_event call.
#include <stdint.h>

#include "firmware/core/node.hpp"
#include "firmware/mega/adxl345.hpp"

namespace gaitlab {
namespace mega {

class SensorGuard {
 public:
  explicit SensorGuard(Adxl345& accel) : accel_(accel) {}

  // Forwarded from Hal::on_event.
  void on_event(node::Event event) {
    if (event == node::Event::SessionStarted) session_started_ = true;
  }

  // Call after every Node::poll(). Returns true when it raised the fault.
  bool service(node::Node& node) {
    if (!session_started_) return false;
    session_started_ = false;
    // A sensor plugged in since start-up is picked up here; one that vanished is reported.
    if (accel_.init() == AccelStatus::Ok) return false;
    node.raise_fault(proto::FaultCode::SensorMissing, accel_.last_devid());
    return true;
  }

 private:
  Adxl345& accel_;
  bool session_started_ = false;
};

}  // namespace mega
}  // namespace gaitlab
