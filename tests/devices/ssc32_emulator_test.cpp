// The SSC-32 emulation against command lines written as in the Lynxmotion SSC-32 manual (ver 2.0),
// where "<cr>" is the carriage-return byte.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "sim/devices/ssc32_emulator.hpp"

namespace {

using gaitlab::sim::Ssc32Emulator;

void send(Ssc32Emulator& ssc, const std::string& text) {
  ssc.receive(reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

std::string output_text(Ssc32Emulator& ssc) {
  const std::vector<uint8_t> out = ssc.take_output();
  return std::string(out.begin(), out.end());
}

}  // namespace

TEST_CASE("a channel that never had a pulse reads 0 and a first move without T or S jumps at once",
          "[ssc32]") {
  Ssc32Emulator ssc;
  CHECK(ssc.pulse_us(5) == 0.0);
  send(ssc, "#5 P1600 \r");
  CHECK(ssc.pulse_us(5) == 1600.0);
  CHECK_FALSE(ssc.moving());
  send(ssc, "#5 P1000\r");  // neither T nor S: the pulse jumps
  CHECK(ssc.pulse_us(5) == 1000.0);
  CHECK_FALSE(ssc.moving());
  CHECK(ssc.lines_executed() == 2);
}

TEST_CASE("a move with speed takes |dpw| / spd seconds and moves linearly", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#5 P1000\r");
  send(ssc, "#5 P1600 S750 \r");  // 600 us at 750 us/s = 0.8 s
  CHECK(ssc.moving());
  CHECK(ssc.pulse_us(5) == Approx(1000.0));
  ssc.advance(0.4);
  CHECK(ssc.pulse_us(5) == Approx(1300.0));
  ssc.advance(0.3);
  CHECK(ssc.pulse_us(5) == Approx(1525.0));
  CHECK(ssc.moving());
  ssc.advance(0.1 + 1e-9);
  CHECK(ssc.pulse_us(5) == Approx(1600.0));
  CHECK_FALSE(ssc.moving());
}

TEST_CASE("a group move with T makes both servos start and arrive together", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#5 P1500 #10 P1500\r");
  send(ssc, "#5 P1600 #10 P750 T2500 \r");
  ssc.advance(1.25);
  CHECK(ssc.pulse_us(5) == Approx(1550.0));
  CHECK(ssc.pulse_us(10) == Approx(1125.0));
  ssc.advance(1.25 - 1e-6);
  CHECK(ssc.moving());
  CHECK(ssc.pulse_us(5) < 1600.0);
  CHECK(ssc.pulse_us(10) > 750.0);
  ssc.advance(2e-6);
  CHECK_FALSE(ssc.moving());
  CHECK(ssc.pulse_us(5) == 1600.0);
  CHECK(ssc.pulse_us(10) == 750.0);
}

TEST_CASE("a group's duration is the larger of T and the slowest servo's |dpw| / spd", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#0P1000#1P1000\r");
  // Servo 0 at 500 us/s needs 2 s for 1000 us; T asks for 1 s; servo 1 follows the 2 s as well.
  send(ssc, "#0 P2000 S500 #1 P1500 T1000\r");
  ssc.advance(1.0);
  CHECK(ssc.pulse_us(0) == Approx(1500.0));
  CHECK(ssc.pulse_us(1) == Approx(1250.0));
  ssc.advance(0.999);
  CHECK(ssc.moving());
  CHECK(ssc.pulse_us(1) < 1500.0);
  ssc.advance(0.002);
  CHECK(ssc.pulse_us(0) == 2000.0);
  CHECK(ssc.pulse_us(1) == 1500.0);

  // T longer than the speed allows wins the other way round.
  send(ssc, "#0 P1900 S1000 T3000\r");
  ssc.advance(1.5);
  CHECK(ssc.pulse_us(0) == Approx(1950.0));
}

TEST_CASE("spaces-free and lower-case command lines are the same commands", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#0P1500#1P1600T1000\r");
  CHECK(ssc.pulse_us(0) == 1500.0);
  CHECK(ssc.pulse_us(1) == 1600.0);
  send(ssc, "#0 p1000 t500\r");
  ssc.advance(0.25);
  CHECK(ssc.pulse_us(0) == Approx(1250.0));
  send(ssc, "ver\r");
  CHECK(output_text(ssc) == "SSC32-V2.50USB\r");
}

TEST_CASE("ESC discards the line typed so far", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P900\x1b#0 P2000\r");
  CHECK(ssc.pulse_us(0) == 2000.0);
  CHECK(ssc.lines_executed() == 1);
  CHECK(ssc.lines_ignored() == 0);

  // What came before the ESC is gone: channel 1 never gets its pulse.
  send(ssc, "#1 P900 #2 P1000\x1b#0 P1800\r");
  CHECK(ssc.pulse_us(1) == 0.0);
  CHECK(ssc.pulse_us(2) == 0.0);
  CHECK(ssc.pulse_us(0) == 1800.0);
  send(ssc, "#1 P900\x1b\r");
  CHECK(ssc.pulse_us(1) == 0.0);
  CHECK(ssc.lines_executed() == 2);
}

TEST_CASE("LF is ignored so CR LF line endings work", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#3 P1700\r\n#4 P1800\r\n");
  CHECK(ssc.pulse_us(3) == 1700.0);
  CHECK(ssc.pulse_us(4) == 1800.0);
  CHECK(ssc.lines_ignored() == 0);
}

TEST_CASE("Q answers + while the group moves and . once it has finished", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "Q\r");
  CHECK(output_text(ssc) == ".");
  send(ssc, "#0 P1500\r#0 P2000 T1000\r");
  send(ssc, "Q\r");
  CHECK(output_text(ssc) == "+");
  ssc.advance(0.5);
  send(ssc, "Q\r");
  CHECK(output_text(ssc) == "+");
  ssc.advance(0.5);
  send(ssc, "Q\r");
  CHECK(output_text(ssc) == ".");
}

TEST_CASE("QP answers the current pulse / 10 as one binary byte", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#5 P1500\r");
  send(ssc, "QP 5\r");
  std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] == 150);

  send(ssc, "#5 P2000 T1000\r");
  ssc.advance(0.5);  // 1750 us now
  send(ssc, "QP 5\r");
  out = ssc.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] == 175);

  ssc.advance(0.001);  // 1751 us rounds to 175
  send(ssc, "QP5\r");
  out = ssc.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] == 175);
}

TEST_CASE("several QP in one line answer one byte each in order, 0 for a channel never set", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P600 #2 P2500\r");
  send(ssc, "QP 0 QP 1 QP 2\r");
  const std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 3);
  CHECK(out[0] == 60);
  CHECK(out[1] == 0);
  CHECK(out[2] == 250);
}

TEST_CASE("VER answers the version text ending in CR", "[ssc32]") {
  Ssc32Emulator ssc("SSC32-V2.03XE");
  send(ssc, "VER\r");
  CHECK(output_text(ssc) == "SSC32-V2.03XE\r");
  CHECK(ssc.take_output().empty());
}

TEST_CASE("pulses are clamped to 500..2500", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#1 P3000 #2 P100\r");
  CHECK(ssc.pulse_us(1) == 2500.0);
  CHECK(ssc.pulse_us(2) == 500.0);
}

TEST_CASE("input arriving one byte at a time is executed when the CR arrives", "[ssc32]") {
  Ssc32Emulator ssc;
  const std::string move = "#5 P1600 #10 P750 T2500 ";
  for (char c : move) ssc.receive(reinterpret_cast<const uint8_t*>(&c), 1);
  CHECK(ssc.pulse_us(5) == 0.0);
  CHECK(ssc.lines_executed() == 0);
  send(ssc, "\r");
  CHECK(ssc.pulse_us(5) == 1600.0);
  CHECK(ssc.pulse_us(10) == 750.0);

  const std::string query = "QP 5 QP 10\r";
  for (char c : query) ssc.receive(reinterpret_cast<const uint8_t*>(&c), 1);
  const std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 2);
  CHECK(out[0] == 160);
  CHECK(out[1] == 75);
}

TEST_CASE("a move on a moving channel starts from its current pulse", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P1000\r#0 P2000 T1000\r");
  ssc.advance(0.5);  // at 1500
  send(ssc, "#0 P1000 T500\r");
  CHECK(ssc.pulse_us(0) == Approx(1500.0));
  ssc.advance(0.25);
  CHECK(ssc.pulse_us(0) == Approx(1250.0));
  ssc.advance(0.25);
  CHECK(ssc.pulse_us(0) == Approx(1000.0));
}

TEST_CASE("a channel outside the group keeps following its own earlier move", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P1000 #1 P1000\r#0 P2000 T1000\r");
  ssc.advance(0.5);
  send(ssc, "#1 P1200\r");
  CHECK(ssc.pulse_us(1) == 1200.0);
  ssc.advance(0.25);
  CHECK(ssc.pulse_us(0) == Approx(1750.0));
}

TEST_CASE("unknown text and invalid channels are ignored and counted", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "HELLO\r");
  send(ssc, "#32 P1500\r");
  send(ssc, "#abc P1500\r");
  send(ssc, "#1 P1234567\r");
  send(ssc, "QP 40\r");
  send(ssc, std::string(300, 'X') + "\r");  // longer than any command: dropped whole
  CHECK(ssc.lines_ignored() == 6);
  CHECK(ssc.lines_executed() == 0);
  CHECK(ssc.take_output().empty());
  for (int ch = 0; ch < Ssc32Emulator::kChannels; ++ch) CHECK(ssc.pulse_us(ch) == 0.0);

  // One bad servo does not spoil the valid one beside it.
  send(ssc, "#40 P1500 #7 P1700\r");
  CHECK(ssc.pulse_us(7) == 1700.0);
  CHECK(ssc.lines_executed() == 1);
  CHECK(ssc.lines_ignored() == 6);
}

TEST_CASE("STOP holds a moving channel where it is", "[ssc32]") {
  Ssc32Emulator ssc;
  send(ssc, "#4 P1000\r#4 P2000 T1000\r");
  ssc.advance(0.3);
  send(ssc, "STOP 4\r");
  ssc.advance(0.5);
  CHECK(ssc.pulse_us(4) == Approx(1300.0));
}

TEST_CASE("reply fault names round-trip and an unknown name is refused", "[ssc32][fault]") {
  using gaitlab::sim::Ssc32ReplyFault;
  for (Ssc32ReplyFault f : {Ssc32ReplyFault::None, Ssc32ReplyFault::Garbled, Ssc32ReplyFault::Short,
                            Ssc32ReplyFault::Extra}) {
    CHECK(gaitlab::sim::parse_ssc32_reply_fault(gaitlab::sim::ssc32_reply_fault_name(f)) == f);
  }
  CHECK_FALSE(gaitlab::sim::parse_ssc32_reply_fault("noisy").has_value());
  CHECK_FALSE(gaitlab::sim::parse_ssc32_reply_fault("").has_value());
}

TEST_CASE("garbled replies keep their length but no byte is a valid answer", "[ssc32][fault]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P1500 #1 P2000\r");
  ssc.set_reply_fault(gaitlab::sim::Ssc32ReplyFault::Garbled);

  send(ssc, "Q\r");
  std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] != '.');
  CHECK(out[0] != '+');

  send(ssc, "QP 0 QP 1\r");
  out = ssc.take_output();
  REQUIRE(out.size() == 2);
  for (uint8_t b : out) CHECK((b * 10 < Ssc32Emulator::kMinPulseUs || b * 10 > Ssc32Emulator::kMaxPulseUs));

  send(ssc, "VER\r");
  out = ssc.take_output();
  REQUIRE(out.size() == std::string("SSC32-V2.50USB\r").size());
  CHECK(out.back() == '\r');
  for (size_t i = 0; i + 1 < out.size(); ++i) CHECK(out[i] > 0x7E);
  CHECK(ssc.replies_faulted() == 3);
}

TEST_CASE("short replies lack their last byte", "[ssc32][fault]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P1500 #1 P2000\r");
  ssc.set_reply_fault(gaitlab::sim::Ssc32ReplyFault::Short);
  send(ssc, "Q\r");
  CHECK(ssc.take_output().empty());
  send(ssc, "QP 0 QP 1\r");
  const std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] == 150);
  send(ssc, "VER\r");
  CHECK(output_text(ssc) == "SSC32-V2.50USB");
  CHECK(ssc.replies_faulted() == 3);
}

TEST_CASE("extra replies are the right answer followed by junk", "[ssc32][fault]") {
  Ssc32Emulator ssc;
  send(ssc, "#0 P1500\r");
  ssc.set_reply_fault(gaitlab::sim::Ssc32ReplyFault::Extra);
  send(ssc, "Q\r");
  std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 3);
  CHECK(out[0] == '.');
  send(ssc, "QP 0\r");
  out = ssc.take_output();
  REQUIRE(out.size() == 3);
  CHECK(out[0] == 150);
  send(ssc, "VER\r");
  CHECK(output_text(ssc).rfind("SSC32-V2.50USB\r", 0) == 0);
}

TEST_CASE("a reply fault spoils only replies: moves still run and clearing it restores the answers",
          "[ssc32][fault]") {
  Ssc32Emulator ssc;
  ssc.set_reply_fault(gaitlab::sim::Ssc32ReplyFault::Garbled);
  send(ssc, "#4 P1000\r#4 P2000 T1000\r");
  ssc.advance(0.5);
  CHECK(ssc.pulse_us(4) == Approx(1500.0));
  CHECK(ssc.take_output().empty());  // a move has no answer to spoil
  CHECK(ssc.replies_faulted() == 0);

  ssc.set_reply_fault(gaitlab::sim::Ssc32ReplyFault::None);
  CHECK(ssc.reply_fault() == gaitlab::sim::Ssc32ReplyFault::None);
  send(ssc, "Q\r");
  CHECK(output_text(ssc) == "+");
  send(ssc, "QP 4\r");
  const std::vector<uint8_t> out = ssc.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] == 150);
  CHECK(ssc.replies_faulted() == 0);
}
