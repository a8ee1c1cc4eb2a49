#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace {

struct Result {
  int exit_code;
  std::string output;  // stdout and stderr
};

Result run_brat_node(const std::string& args) {
  const std::string cmd = std::string(GAITLAB_BIN_DIR) + "/brat-node " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::string out;
  char buf[256];
  while (size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int status = ::pclose(p);
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), out};
}

}  // namespace

TEST_CASE("brat-node --self-test passes without hardware", "[pi][binary]") {
  const Result r = run_brat_node("--self-test");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("brat-node self-test: ok") != std::string::npos);
}

TEST_CASE("brat-node --help lists its flags and exits 0", "[pi][binary]") {
  const Result r = run_brat_node("--help");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("--listen URL") != std::string::npos);
  CHECK(r.output.find("--link-baud N=250000") != std::string::npos);
}

TEST_CASE("brat-node names a bad flag value and exits 2", "[pi][binary]") {
  const Result r = run_brat_node("--listen tcp://127.0.0.1:0 --ssc32-baud 4800");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--ssc32-baud: '4800' is not one of 9600, 38400, 115200") != std::string::npos);
}

TEST_CASE("brat-node without a host link is a usage error", "[pi][binary]") {
  const Result r = run_brat_node("");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--listen") != std::string::npos);
}

TEST_CASE("brat-node names a bad config value and exits 2", "[pi][binary]") {
  const std::string path = "/tmp/gaitlab-test-brat-bad-" + std::to_string(::getpid()) + ".json";
  {
    std::ifstream in(GAITLAB_SOURCE_DIR "/firmware/pi/brat.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string from = "\"channel\": 2,";
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), "\"channel\": 40,");
    std::ofstream(path) << text;
  }
  const Result r = run_brat_node("--config " + path + " --listen tcp://127.0.0.1:0");
  std::remove(path.c_str());
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("joints[3].channel: 40 is not in 0..31") != std::string::npos);
}

TEST_CASE("brat-node with a missing SSC-32 port fails naming the port", "[pi][binary]") {
  const Result r = run_brat_node("--ssc32 /nonexistent/tty --listen tcp://127.0.0.1:0");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("/nonexistent/tty") != std::string::npos);
}

TEST_CASE("brat-node refuses a secret file that other users can read, naming it, and exits 2",
          "[pi][binary]") {
  const std::string path = "/tmp/gaitlab-test-brat-secret-" + std::to_string(::getpid());
  std::ofstream(path) << "hunter2\n";
  ::chmod(path.c_str(), 0644);
  const Result r = run_brat_node("--listen tcp://127.0.0.1:0 --secret-file " + path);
  std::remove(path.c_str());
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("secret file '" + path + "' is readable or writable by every user (mode 0644)") !=
        std::string::npos);
  CHECK(r.output.find("chmod 600 " + path) != std::string::npos);
}
