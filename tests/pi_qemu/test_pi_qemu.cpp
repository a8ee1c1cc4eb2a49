// The Raspberry Pi cross build (build-pi/, preset pi) seen from the default build: its programs are
// 32-bit ARM, and its tests and brat-node's self-test pass under qemu-arm. A missing build-pi is a
// failure, not a skip: CI (tools/test) builds it before running this.
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/integration/child_process.hpp"
#include "tests/pi_qemu/elf_header.hpp"

namespace {

namespace fs = std::filesystem;
using gaitlab::test::ChildProcess;
using gaitlab::test::read_elf_header;

const std::string kPiBuildDir = GAITLAB_PI_BUILD_DIR;
const std::string kHowToBuild =
    "run `cmake --preset pi && cmake --build --preset pi` in " GAITLAB_SOURCE_DIR " first";
// qemu runs the ARM code several times slower than native; a whole test binary takes seconds.
constexpr auto kQemuTimeout = std::chrono::seconds(300);

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void require_pi_program(const std::string& path) {
  INFO("the Pi cross build is missing " << path << ": " << kHowToBuild);
  REQUIRE(fs::is_regular_file(path));
}

void require_qemu() {
  INFO("qemu-arm was not found when this build was configured: run tools/install-deps (qemu-user)");
  REQUIRE(std::string(GAITLAB_QEMU_ARM) != "");
}

struct QemuRun {
  int exit_code;
  std::string out, err;
};

QemuRun run_under_qemu(const std::string& program, std::vector<std::string> args) {
  std::vector<std::string> argv{GAITLAB_QEMU_ARM, "-L", GAITLAB_ARM_SYSROOT, program};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess child(argv);
  const auto code = child.wait_exit(kQemuTimeout);
  INFO(program << " under qemu-arm did not finish within " << kQemuTimeout.count() << " s");
  REQUIRE(code.has_value());
  return {*code, child.out(), child.err()};
}

void require_arm_elf(const std::string& path) {
  require_pi_program(path);
  const auto h = read_elf_header(path);
  INFO(path << " is not an ELF file");
  REQUIRE(h.has_value());
  INFO(path << ": class " << h->elf_class << ", data " << h->data << ", e_machine " << h->machine);
  CHECK(h->elf_class == gaitlab::test::kElfClass32);
  CHECK(h->data == gaitlab::test::kElfDataLittle);
  CHECK(h->machine == gaitlab::test::kElfMachineArm);
}

// brat-node is being written beside this build: the Pi build has it once firmware/pi defines it.
bool sources_define_brat_node() {
  return read_text(GAITLAB_SOURCE_DIR "/firmware/pi/CMakeLists.txt").find("add_executable(brat-node") !=
         std::string::npos;
}

}  // namespace

TEST_CASE("the ELF reader tells this host test binary apart from an ARM one") {
  const auto self = read_elf_header("/proc/self/exe");
  REQUIRE(self.has_value());
#if defined(__x86_64__)
  CHECK(self->machine == gaitlab::test::kElfMachineX86_64);
#endif
  CHECK(self->machine != gaitlab::test::kElfMachineArm);
  CHECK_FALSE(read_elf_header(GAITLAB_SOURCE_DIR "/CMakeLists.txt").has_value());
  CHECK_FALSE(read_elf_header(GAITLAB_SOURCE_DIR "/no/such/file").has_value());
}

TEST_CASE("the pi build's test programs are 32-bit little-endian ARM executables") {
  INFO("no Pi cross build at " << kPiBuildDir << ": " << kHowToBuild);
  REQUIRE(fs::is_directory(kPiBuildDir));
  require_arm_elf(kPiBuildDir + "/tests/test_protocol");
  require_arm_elf(kPiBuildDir + "/tests/test_node");
}

TEST_CASE("the ARM protocol tests pass under qemu-arm") {
  require_qemu();
  const std::string program = kPiBuildDir + "/tests/test_protocol";
  require_pi_program(program);
  const auto run = run_under_qemu(program, {});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
  CHECK(run.out.find("All tests passed") != std::string::npos);
}

TEST_CASE("the ARM node core tests pass under qemu-arm") {
  require_qemu();
  const std::string program = kPiBuildDir + "/tests/test_node";
  require_pi_program(program);
  const auto run = run_under_qemu(program, {});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
  CHECK(run.out.find("All tests passed") != std::string::npos);
}

TEST_CASE("the ARM brat-node passes its self-test under qemu-arm once firmware/pi defines it") {
  const std::string program = kPiBuildDir + "/bin/brat-node";
  if (!sources_define_brat_node()) {
    // Nothing to run yet; but a stale binary would mean the check below tests an old program.
    WARN("firmware/pi/CMakeLists.txt defines no brat-node yet: its self-test is not checked");
    CHECK_FALSE(fs::exists(program));
    return;
  }
  require_qemu();
  INFO("firmware/pi defines brat-node but " << program << " is missing: " << kHowToBuild);
  REQUIRE(fs::is_regular_file(program));
  require_arm_elf(program);
  const auto run = run_under_qemu(program, {"--self-test"});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
}
