#include <catch2/catch.hpp>

#include "firmware/mega/clock.hpp"
#include "firmware/mega/link_leds.hpp"
#include "firmware/mega/ring_buffer.hpp"
#include "firmware/mega/serial_buffers.hpp"

using gaitlab::mega::RingBuffer;
using gaitlab::mega::SerialBuffers;

TEST_CASE("ring buffer returns bytes in order across many wraps", "[mega][ring]") {
  RingBuffer<8> ring;
  uint8_t next_in = 0, next_out = 0;
  for (int round = 0; round < 100; ++round) {
    const int burst = 1 + round % 8;
    for (int i = 0; i < burst; ++i) REQUIRE(ring.push(next_in++));
    REQUIRE(ring.size() == burst);
    uint8_t b = 0;
    while (ring.pop(b)) REQUIRE(b == next_out++);
  }
  REQUIRE(next_in == next_out);
  REQUIRE(ring.overflows() == 0);
}

TEST_CASE("full ring refuses new bytes, counts them and keeps the unread ones", "[mega][ring]") {
  RingBuffer<4> ring;
  for (uint8_t i = 0; i < 4; ++i) REQUIRE(ring.push(i));
  REQUIRE_FALSE(ring.push(99));
  REQUIRE_FALSE(ring.push(98));
  REQUIRE(ring.overflows() == 2);
  REQUIRE(ring.free_space() == 0);
  for (uint8_t i = 0; i < 4; ++i) {
    uint8_t b = 0xFF;
    REQUIRE(ring.pop(b));
    REQUIRE(b == i);
  }
  uint8_t b = 0;
  REQUIRE_FALSE(ring.pop(b));
  REQUIRE(ring.empty());
}

TEST_CASE("largest ring with 8-bit counters holds exactly its capacity", "[mega][ring]") {
  RingBuffer<128> ring;
  int accepted = 0;
  for (int i = 0; i < 200; ++i) accepted += ring.push(static_cast<uint8_t>(i)) ? 1 : 0;
  REQUIRE(accepted == 128);
  REQUIRE(ring.size() == 128);
  REQUIRE(ring.overflows() == 200 - 128);
}

TEST_CASE("uart data overrun and a full rx ring are both counted as overruns", "[mega][serial]") {
  SerialBuffers serial;
  serial.on_rx(0, 'a');
  serial.on_rx(gaitlab::mega::kUcsraDataOverrun, 'b');  // a byte before 'b' was lost in hardware
  REQUIRE(serial.overruns() == 1);
  for (int i = 0; i < SerialBuffers::kRxCapacity + 5; ++i) serial.on_rx(0, 'x');
  // 'a' and 'b' plus 126 'x' fit; the other 7 'x' are lost and counted.
  REQUIRE(serial.overruns() == 1 + 7);
  uint8_t buf[256];
  const size_t n = serial.read(buf, sizeof buf);
  REQUIRE(n == SerialBuffers::kRxCapacity);
  REQUIRE(buf[0] == 'a');
  REQUIRE(buf[1] == 'b');
  REQUIRE(buf[2] == 'x');
}

TEST_CASE("serial write accepts what fits and the tx isr drains it in order", "[mega][serial]") {
  SerialBuffers serial;
  uint8_t data[200];
  for (int i = 0; i < 200; ++i) data[i] = static_cast<uint8_t>(i);
  REQUIRE(serial.write(data, 200) == SerialBuffers::kTxCapacity);
  REQUIRE(serial.tx_pending());
  uint8_t b = 0;
  for (int i = 0; i < SerialBuffers::kTxCapacity; ++i) {
    REQUIRE(serial.next_tx(b));
    REQUIRE(b == i);
  }
  REQUIRE_FALSE(serial.next_tx(b));
  REQUIRE_FALSE(serial.tx_pending());
}

TEST_CASE("micros counts 4 us per timer0 tick and 1024 us per overflow", "[mega][clock]") {
  using gaitlab::mega::clock_micros;
  REQUIRE(clock_micros(0, 0, false) == 0);
  REQUIRE(clock_micros(0, 10, false) == 40);
  REQUIRE(clock_micros(3, 10, false) == 3 * 1024 + 40);
}

TEST_CASE("micros counts an overflow the isr has not seen yet only after the wrap", "[mega][clock]") {
  using gaitlab::mega::clock_micros;
  // TCNT0 wrapped to 2 while interrupts were blocked: TOV0 pending, the ISR has not counted it.
  REQUIRE(clock_micros(5, 2, true) == 6 * 1024 + 8);
  // TCNT0 read as 255 just before the wrap; TOV0 set by the time the flag was read.
  REQUIRE(clock_micros(5, 255, true) == 5 * 1024 + 255 * 4);
}

TEST_CASE("micros wraps at 2^32 so wrap-safe differences stay right", "[mega][clock]") {
  using gaitlab::mega::clock_micros;
  const uint32_t overflows_at_wrap = (1u << 22);  // 2^22 overflows * 1024 us = 2^32 us
  const uint32_t before = clock_micros(overflows_at_wrap - 1, 250, false);
  const uint32_t after = clock_micros(overflows_at_wrap, 5, false);
  REQUIRE(after < before);
  REQUIRE(static_cast<uint32_t>(after - before) == (256 - 250 + 5) * 4u);
}

TEST_CASE("leds show session, fault until recovery, and a blinking heartbeat", "[mega][leds]") {
  using gaitlab::mega::LinkLeds;
  using gaitlab::node::Event;
  using gaitlab::proto::NodeState;
  LinkLeds leds;
  const uint8_t session = 1 << gaitlab::mega::kLedSessionBit;
  const uint8_t fault = 1 << gaitlab::mega::kLedFaultBit;
  const uint8_t beat = 1 << gaitlab::mega::kLedHeartbeatBit;
  REQUIRE(leds.bits(NodeState::NoSession, 0) == 0);
  REQUIRE(leds.bits(NodeState::NoSession, 600) == beat);
  leds.on_event(Event::SessionStarted);
  REQUIRE(leds.bits(NodeState::Ready, 0) == session);
  leds.on_event(Event::LinkTimeout);
  REQUIRE(leds.bits(NodeState::NoSession, 0) == fault);
  leds.on_event(Event::SessionStarted);
  REQUIRE(leds.bits(NodeState::Ready, 0) == session);
  REQUIRE((leds.bits(NodeState::Estopped, 0) & fault) != 0);
  REQUIRE((LinkLeds::led_mask() & (session | fault | beat)) == (session | fault | beat));
}

#include "firmware/mega/board_info.hpp"
#include "sim/mega/mega_model.hpp"

TEST_CASE("capabilities name the mega, firmware 0.1.0, the reset cause and the emulator's limits",
          "[mega][caps]") {
  const uint8_t mcusr = 0x08;  // WDRF: a watchdog reset
  const gaitlab::node::BoardInfo info = gaitlab::mega::mega_board_info(mcusr);
  REQUIRE(info.robot == gaitlab::proto::RobotKind::Mega);
  REQUIRE(info.fw_major == 0);
  REQUIRE(info.fw_minor == 1);
  REQUIRE(info.fw_patch == 0);
  REQUIRE(info.reset_cause == mcusr);
  REQUIRE(info.sensor == gaitlab::proto::SensorKind::Adxl345);
  REQUIRE(info.accel_lsb_per_g == 256);
  REQUIRE(info.joint_count == gaitlab::sim::MegaModel::kJoints);
  for (int j = 0; j < gaitlab::sim::MegaModel::kJoints; ++j) {
    INFO("joint " << j);
    REQUIRE(info.joints[j].kind == gaitlab::proto::JointKind::StepperSteps);
    REQUIRE(info.joints[j].min == gaitlab::sim::MegaModel::kJointLimits[j].min_steps);
    REQUIRE(info.joints[j].max == gaitlab::sim::MegaModel::kJointLimits[j].max_steps);
  }
}
