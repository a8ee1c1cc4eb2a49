// The Mega's sensor guard with the real node core: a fake board (tests/node) for the node, the fake
// TWI bus for the ADXL345 the guard re-probes.
#include <catch2/catch.hpp>

#include "firmware/core/node.hpp"
#include "firmware/mega/adxl345.hpp"
#include "firmware/mega/board_info.hpp"
#include "firmware/mega/sensor_guard.hpp"
#include "firmware/mega/twi_master.hpp"
#include "tests/mega/fake_twi.hpp"
#include "tests/node/fake_hal.hpp"
#include "tests/node/host_peer.hpp"

namespace mega = gaitlab::mega;
namespace node = gaitlab::node;
namespace proto = gaitlab::proto;

namespace {

struct Bench {
  node::test::FakeHal hal{1000};
  node::test::HostPeer host{hal};
  node::Node core{hal, mega::mega_board_info(0x01)};
  mega::test::FakeTwi bus;
  mega::TwiMaster twi{bus};
  mega::Adxl345 accel{twi, mega::kAdxl345Address};
  mega::SensorGuard guard{accel};

  // One main-loop turn as avr_main.cpp runs it: poll, forward the node's events, service the guard.
  bool turn() {
    const size_t seen = hal.events.size();
    core.poll();
    for (size_t i = seen; i < hal.events.size(); ++i) guard.on_event(hal.events[i].first);
    return guard.service(core);
  }
  void start_session() {
    host.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 42, 0, {}});
    hal.advance_ms(1);
  }
};

}  // namespace

TEST_CASE("a missing accelerometer is a SensorMissing fault once a session starts", "[mega][sensor]") {
  Bench b;
  b.bus.slave_present = false;
  b.twi.begin();
  REQUIRE(b.accel.init() == mega::AccelStatus::NoAnswer);
  REQUIRE_FALSE(b.turn());  // no session yet: nothing to report to
  b.start_session();
  REQUIRE(b.turn());
  REQUIRE(b.core.state() == proto::NodeState::Faulted);
  REQUIRE(b.core.last_fault() == proto::FaultCode::SensorMissing);
  const auto faults = b.host.take<proto::Fault>();
  REQUIRE_FALSE(faults.empty());
  REQUIRE(faults.back().code == proto::FaultCode::SensorMissing);
  REQUIRE(b.hal.stop_calls > 0);  // motors off with the fault
  // Only once per session start, not on every loop.
  REQUIRE_FALSE(b.turn());
}

TEST_CASE("a wrong device id reports the id it read in the fault detail", "[mega][sensor]") {
  Bench b;
  b.bus.regs[0] = 0x68;
  b.twi.begin();
  b.start_session();
  REQUIRE(b.turn());
  const auto faults = b.host.take<proto::Fault>();
  REQUIRE_FALSE(faults.empty());
  REQUIRE(faults.back().code == proto::FaultCode::SensorMissing);
  REQUIRE(faults.back().detail == 0x68);
}

TEST_CASE("a present accelerometer lets the session run and gets configured", "[mega][sensor]") {
  Bench b;
  b.bus.regs[0] = 0xE5;
  b.twi.begin();
  b.start_session();
  REQUIRE_FALSE(b.turn());
  REQUIRE(b.core.state() == proto::NodeState::Ready);
  REQUIRE(b.host.take<proto::Fault>().empty());
  REQUIRE(b.bus.regs[0x2D] == 0x08);  // re-probed and put in measure mode at session start
}
