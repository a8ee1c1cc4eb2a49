// The rig itself: gaitlab-avr-sim refuses what is not an AVR program, reports every way a program
// can stop running, and its USART0 receiver loses bytes exactly when the ATmega2560's would.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "tests/hil/hil_support.hpp"
#include "tests/integration/child_process.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::test;
namespace fs = std::filesystem;

namespace {

// The fixture ELF loaded on a board whose events are collected.
struct FixtureBoard {
  explicit FixtureBoard(const std::string& name) : board(options(name)), host(board) {}
  static gaitlab::sim::AvrSimOptions options(const std::string& name) {
    INFO("no fixture " << fixture_elf(name) << ": build the test_hil target (it needs avr-gcc)");
    REQUIRE(fs::exists(fixture_elf(name)));
    gaitlab::sim::AvrSimOptions o;
    o.elf_path = fixture_elf(name).string();
    return o;
  }
  std::vector<std::string> reset_causes() const {
    std::vector<std::string> causes;
    for (const auto& e : host.seen) {
      if (e["event"] == "reset") causes.push_back(e["cause"]);
    }
    return causes;
  }
  gaitlab::sim::AvrBoard board;
  InProcessHost host;
};

constexpr uint16_t kReaderDorCount = 20;   // r20 in fixtures.S
constexpr uint16_t kReaderByteCount = 21;  // r21

}  // namespace

TEST_CASE("gaitlab-avr-sim refuses a file that is not an AVR program, names it and exits 2 before listening") {
  require_elf();
  const fs::path dir = fresh_dir("gaitlab-hil", "notelf");
  const fs::path text = dir / "notes.txt";
  std::ofstream(text) << "not a firmware\n";
  const fs::path empty = dir / "empty.elf";
  std::ofstream{empty};
  const fs::path truncated = dir / "truncated.elf";
  {
    std::ifstream in(kElf, std::ios::binary);
    std::vector<char> head(4000);
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    std::ofstream(truncated, std::ios::binary).write(head.data(), in.gcount());
  }
  const std::vector<std::pair<fs::path, std::string>> cases = {
      {text, "not an ELF"},        {empty, "not an ELF"},           {truncated, "truncated"},
      {bin("hostd"), "not an AVR"}, {dir, "directory"},             {dir / "missing.elf", "cannot be read"}};
  for (const auto& [file, why] : cases) {
    INFO(file.string());
    const fs::path pty = dir / "pty";
    ChildProcess sim({bin("gaitlab-avr-sim"), "--elf", file.string(), "--pty", pty.string(), "--fast"});
    REQUIRE(sim.wait_exit(10s) == 2);
    INFO(sim.err());
    CHECK_THAT(sim.err(), Catch::Contains(file.string()) && Catch::Contains(why));
    CHECK_THAT(sim.out(), !Catch::Contains("listening"));
    CHECK_THAT(sim.err(), !Catch::Contains("Success"));
    CHECK(!fs::exists(pty));
  }
  fs::remove_all(dir);
}

TEST_CASE("a program that never feeds its watchdog is reported as a reset with cause watchdog each time it fires") {
  FixtureBoard f("watchdog");
  f.board.run_for(0.1);
  const auto causes = f.reset_causes();
  // WDTO_15MS is 16 ms at 5 V (2048 cycles of the 128 kHz oscillator): six resets in 100 ms.
  CHECK(causes.size() == 6);
  CHECK(std::all_of(causes.begin(), causes.end(), [](const auto& c) { return c == "watchdog"; }));
  REQUIRE(!f.host.seen.empty());
  CHECK(f.host.seen.front()["sim_time_s"].get<double>() == Approx(0.016).margin(0.001));
  CHECK(f.board.running());
}

TEST_CASE("a jump to the reset vector without a reset is reported as a reset with cause jump_to_0") {
  FixtureBoard f("jump_to_0");
  f.board.run_for(0.05);
  const auto causes = f.reset_causes();
  REQUIRE(causes.size() >= 2);
  CHECK(std::all_of(causes.begin(), causes.end(), [](const auto& c) { return c == "jump_to_0"; }));
}

TEST_CASE("a program that runs off its end stops gaitlab-avr-sim with a reset event of cause crash and exit 1") {
  const fs::path dir = fresh_dir("gaitlab-hil", "runoff");
  REQUIRE(fs::exists(fixture_elf("run_off")));
  ChildProcess sim({bin("gaitlab-avr-sim"), "--elf", fixture_elf("run_off").string(), "--pty", (dir / "pty").string(), "--fast"});
  REQUIRE(sim.wait_exit(10s) == 1);
  INFO(sim.out());
  const auto resets = events(sim.out(), "reset");
  REQUIRE(resets.size() == 1);
  CHECK(resets[0]["cause"] == "crash");
  const auto exits = events(sim.out(), "exit");
  REQUIRE(exits.size() == 1);
  CHECK(exits[0]["resets"] == 1);
  fs::remove_all(dir);
}

TEST_CASE("bytes sent faster than the program reads them are lost and flagged with DOR0, as on the ATmega2560") {
  FixtureBoard f("reader_slow");
  f.board.run_for(0.001);  // the program has set up USART0
  std::vector<uint8_t> burst(40);
  for (size_t i = 0; i < burst.size(); ++i) burst[i] = static_cast<uint8_t>(i + 1);
  f.board.receive_from_host(burst.data(), burst.size());
  f.board.run_for(0.05);
  const uint64_t delivered = f.board.rx_bytes_delivered();
  const uint64_t lost = f.board.rx_bytes_lost();
  INFO("delivered " << delivered << ", lost " << lost);
  CHECK(delivered + lost == burst.size());
  CHECK(f.board.rx_bytes_ignored() == 0);
  // A read every ~3 byte times with two bytes of FIFO: about one byte in three gets through.
  CHECK(delivered >= 12);
  CHECK(delivered <= 18);
  CHECK(f.board.data_byte(kReaderByteCount) == delivered);
  // The program saw DOR0 with the frames that followed a loss.
  CHECK(f.board.data_byte(kReaderDorCount) >= 1);
  CHECK(f.board.data_byte(kReaderDorCount) <= lost);
}

TEST_CASE("bytes at line rate to a program that keeps up all arrive, one per 640 cycles, none lost") {
  FixtureBoard f("reader_fast");
  f.board.run_for(0.001);
  std::vector<uint8_t> stream(3000);
  for (size_t i = 0; i < stream.size(); ++i) stream[i] = static_cast<uint8_t>(i * 7);
  uint64_t first = 0, last = 0;
  f.board.set_byte_tap([&](bool to_board, uint8_t, uint64_t cycle) {
    if (!to_board) return;
    if (first == 0) first = cycle;
    last = cycle;
  });
  f.board.receive_from_host(stream.data(), stream.size());
  f.board.run_for(0.2);
  CHECK(f.board.rx_bytes_delivered() == stream.size());
  CHECK(f.board.rx_bytes_lost() == 0);
  CHECK(f.board.rx_backlog() == 0);
  CHECK(f.board.data_byte(kReaderByteCount) == stream.size() % 256);
  CHECK(f.board.data_byte(kReaderDorCount) == 0);
  // 10 bits at 250000 baud on a 16 MHz clock: the line rate, not faster.
  CHECK(last - first == (stream.size() - 1) * 640);
}

TEST_CASE("gaitlab-avr-sim cycles prints the firmware's cycles per frame and the highest command rate it sustains") {
  require_elf();
  ChildProcess sim({bin("gaitlab-avr-sim"), "cycles", "--elf", kElf.string()});
  REQUIRE(sim.wait_exit(120s) == 0);
  INFO(sim.out() << sim.err());
  const auto j = nlohmann::json::parse(sim.out());
  const auto& cmd = j["command_and_sample"];
  CHECK(cmd["samples_answered"] == cmd["of"]);
  CHECK(cmd["work_cycles"].get<double>() > 1000.0);
  CHECK(cmd["latency_cycles_last_byte_in_to_first_byte_out"].get<double>() > 0.0);
  CHECK(j["heartbeat"]["work_cycles"].get<double>() > 0.0);
  CHECK(j["idle_loop_iteration_cycles"].get<double>() > 0.0);
  const double max_rate = j["max_command_rate_hz"].get<double>();
  CHECK(max_rate > 50.0);
  CHECK(max_rate <= j["line_rate_bounds_hz"]["commands_in"].get<double>());
  // At the rate it reports every command was answered with nothing lost; just above, not.
  CHECK(j["at_max"]["samples"] == 200);
  CHECK(j["at_max"]["rx_bytes_lost"] == 0);
  CHECK(j["at_max"]["resets"] == 0);
  CHECK(j["above_max"]["samples"].get<int>() < 200);
  REQUIRE(!j["command_and_sample_by_function"].empty());
}
