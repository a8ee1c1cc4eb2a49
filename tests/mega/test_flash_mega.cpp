#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

Result run_flash_mega(const std::string& args) {
  const std::string cmd = std::string(GAITLAB_SOURCE_DIR) + "/tools/flash-mega " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[512];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  return r;
}

std::string temp_hex() {
  const std::string path = std::string(GAITLAB_BIN_DIR) + "/../tests/flash_mega_test.hex";
  std::ofstream(path) << ":00000001FF\n";
  return path;
}

}  // namespace

TEST_CASE("flash-mega dry run prints the avrdude command and exits 0", "[mega][flash]") {
  const std::string hex = temp_hex();
  const Result r = run_flash_mega("--dry-run --port /dev/ttyACM7 --hex " + hex);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.output.find("avrdude -p atmega2560 -c wiring -P /dev/ttyACM7 -b 115200 -D -U flash:w:" +
                        hex + ":i") != std::string::npos);
}

TEST_CASE("flash-mega names a missing port and exits 2", "[mega][flash]") {
  const Result r = run_flash_mega("--port /dev/ttyGAITLAB_NOPE --hex " + temp_hex());
  INFO(r.output);
  REQUIRE(r.exit_code == 2);
  REQUIRE(r.output.find("'/dev/ttyGAITLAB_NOPE' does not exist") != std::string::npos);
}

TEST_CASE("flash-mega reports an avrdude failure with its exit code and exits 4", "[mega][flash]") {
  // /dev/null exists and is writable but is no serial port: avrdude (or its absence) fails at once.
  const Result r = run_flash_mega("--port /dev/null --hex " + temp_hex());
  INFO(r.output);
  REQUIRE(r.exit_code == 4);
  REQUIRE(r.output.find("avrdude") != std::string::npos);
}

TEST_CASE("flash-mega refuses unknown arguments and a missing hex", "[mega][flash]") {
  const Result bad = run_flash_mega("--frobnicate");
  REQUIRE(bad.exit_code == 1);
  REQUIRE(bad.output.find("unknown argument '--frobnicate'") != std::string::npos);
  const Result missing = run_flash_mega("--port /dev/null --hex /nonexistent/gaitlab.hex");
  REQUIRE(missing.exit_code == 5);
  REQUIRE(missing.output.find("/nonexistent/gaitlab.hex") != std::string::npos);
}
