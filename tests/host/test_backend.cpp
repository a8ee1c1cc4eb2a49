// resolve_backend: the one decision of where a run's robot is, for train, eval and compare.
#include <catch2/catch.hpp>

#include "host/app/backend.hpp"
#include "host/config/config_error.hpp"

using namespace gaitlab::host;

namespace {

BackendRequest request(std::string task, std::string robot) {
  BackendRequest r;
  r.command = "train";
  r.task = std::move(task);
  r.robot = std::move(robot);
  return r;
}

}  // namespace

TEST_CASE("a simulated task has no robot: the walker is Simulated, whatever emulator flag is given") {
  BackendRequest r = request("walker", "mega");
  CHECK(resolve_backend(r) == Backend::Simulated);
  r.in_process = true;
  CHECK(resolve_backend(r) == Backend::Simulated);
  CHECK(std::string(backend_name(Backend::Simulated)) == "simulated");
}

TEST_CASE("a port is the robot; without one the Mega's emulator runs over a pty and the BRAT's in-process") {
  BackendRequest mega = request("mega-balance", "mega");
  CHECK(resolve_backend(mega) == Backend::EmulatorPty);
  mega.emulate = true;
  CHECK(resolve_backend(mega) == Backend::EmulatorPty);
  mega.in_process = true;
  CHECK(resolve_backend(mega) == Backend::EmulatorInProcess);

  BackendRequest brat = request("brat-walk", "brat");
  CHECK(resolve_backend(brat) == Backend::EmulatorInProcess);
  brat.port = "tcp://pi:5760";
  CHECK(resolve_backend(brat) == Backend::Port);
  CHECK(std::string(backend_name(Backend::Port)) == "port");
}

TEST_CASE("flags that pick two robots are refused, naming both") {
  BackendRequest r = request("mega-balance", "mega");
  r.port = "/dev/ttyUSB0";
  r.emulate = true;
  CHECK_THROWS_WITH(resolve_backend(r), Catch::Contains("--port /dev/ttyUSB0") && Catch::Contains("--emulate"));
  r.emulate = false;
  r.in_process = true;
  CHECK_THROWS_WITH(resolve_backend(r), Catch::Contains("--in-process") && Catch::Contains("--port /dev/ttyUSB0"));
  BackendRequest walker = request("walker", "mega");
  walker.port = "/dev/ttyUSB0";
  CHECK_THROWS_AS(resolve_backend(walker), ConfigError);
  CHECK_THROWS_WITH(resolve_backend(walker), Catch::Contains("--task walker is simulated only"));
}

TEST_CASE("pushes belong to the emulated Mega's world: with a port or the BRAT they are refused") {
  BackendRequest r = request("mega-balance", "mega");
  r.pushes = true;
  CHECK(resolve_backend(r) == Backend::EmulatorPty);
  r.in_process = true;
  CHECK(resolve_backend(r) == Backend::EmulatorInProcess);
  r.in_process = false;
  r.port = "/dev/ttyUSB0";
  CHECK_THROWS_WITH(resolve_backend(r), Catch::Contains("--pushes") && Catch::Contains("--port /dev/ttyUSB0"));
  BackendRequest brat = request("brat-walk", "brat");
  brat.pushes = true;
  CHECK_THROWS_WITH(resolve_backend(brat), Catch::Contains("--pushes") && Catch::Contains("--robot brat"));
}
