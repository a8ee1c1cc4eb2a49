#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "firmware/pi/brat_config.hpp"

using namespace gaitlab::pi;
using nlohmann::json;

namespace {

json default_json() { return json::parse(default_brat_config_json()); }

// The message of the ConfigError that parsing `j` throws; fails the test when it does not throw.
std::string error_of(const json& j) {
  try {
    (void)parse_brat_config(j.dump());
  } catch (const ConfigError& e) {
    return e.what();
  }
  FAIL("config was accepted: " << j.dump());
  return {};
}

}  // namespace

TEST_CASE("the default config parses into the documented channel map", "[pi][config]") {
  const BratConfig c = default_brat_config();
  CHECK(c.ssc32.port == "/dev/ttyAMA0");
  CHECK(c.ssc32.baud == 115200);
  CHECK(c.ssc32.reply_timeout_ms == 50);
  CHECK(c.i2c.device == "/dev/i2c-1");
  CHECK(c.i2c.address == 0x68);
  REQUIRE(c.joints.size() == 6);
  const int channels[6] = {16, 17, 18, 2, 1, 0};
  const int directions[6] = {1, 1, 1, -1, -1, -1};
  for (size_t i = 0; i < 6; ++i) {
    CHECK(c.joints[i].channel == channels[i]);
    CHECK(c.joints[i].direction == directions[i]);
    CHECK(c.joints[i].min_us == 900);
    CHECK(c.joints[i].max_us == 2100);
  }
  CHECK(c.joints[5].name == "r_ankle");
}

TEST_CASE("firmware/pi/brat.json is the built-in default", "[pi][config]") {
  const BratConfig from_file = load_brat_config(GAITLAB_SOURCE_DIR "/firmware/pi/brat.json");
  CHECK(from_file == default_brat_config());
}

TEST_CASE("the SSC-32 reply timeout may be set for a slow controller", "[pi][config]") {
  json j = default_json();
  j["ssc32"]["reply_timeout_ms"] = 1000;
  CHECK(parse_brat_config(j.dump()).ssc32.reply_timeout_ms == 1000);
}

TEST_CASE("config errors name the key and the value", "[pi][config]") {
  SECTION("channel out of range") {
    json j = default_json();
    j["joints"][3]["channel"] = 40;
    CHECK(error_of(j) == "joints[3].channel: 40 is not in 0..31");
  }
  SECTION("direction other than +-1") {
    json j = default_json();
    j["joints"][1]["direction"] = 2;
    CHECK(error_of(j) == "joints[1].direction: 2 is not 1 or -1");
  }
  SECTION("baud the SSC-32 has no jumper for") {
    json j = default_json();
    j["ssc32"]["baud"] = 57600;
    CHECK(error_of(j) == "ssc32.baud: 57600 is not one of 9600, 38400, 115200");
  }
  SECTION("a reply timeout too short for any controller, or long enough to hide a dead one") {
    json j = default_json();
    j["ssc32"]["reply_timeout_ms"] = 5;
    CHECK(error_of(j) == "ssc32.reply_timeout_ms: 5 is not in 10..5000");
    j["ssc32"]["reply_timeout_ms"] = 60000;
    CHECK(error_of(j) == "ssc32.reply_timeout_ms: 60000 is not in 10..5000");
  }
  SECTION("a string where a number belongs") {
    json j = default_json();
    j["joints"][0]["min_us"] = "900";
    CHECK(error_of(j) == "joints[0].min_us: \"900\" is not an integer");
  }
  SECTION("a missing key") {
    json j = default_json();
    j["joints"][2].erase("offset_us");
    CHECK(error_of(j) == "joints[2].offset_us: missing");
  }
  SECTION("an unknown key (a typo must not fall back to a default)") {
    json j = default_json();
    j["i2c"]["adress"] = 105;
    CHECK(error_of(j) == "i2c.adress: unknown key (value 105)");
  }
  SECTION("two joints on one channel") {
    json j = default_json();
    j["joints"][4]["channel"] = 2;
    CHECK(error_of(j) == "joints[4].channel: 2 is already used by another joint");
  }
  SECTION("limits the wrong way round") {
    json j = default_json();
    j["joints"][0]["min_us"] = 2100;
    j["joints"][0]["max_us"] = 900;
    CHECK(error_of(j) == "joints[0].min_us: 2100 is not below max_us 900");
  }
  SECTION("the wrong number of joints") {
    json j = default_json();
    j["joints"].erase(0);
    CHECK(error_of(j) == "joints: 5 joints, the BRAT has 6");
  }
  SECTION("i2c address beyond 7 bits") {
    json j = default_json();
    j["i2c"]["address"] = 200;
    CHECK(error_of(j) == "i2c.address: 200 is not in 0..127");
  }
  SECTION("not JSON at all") {
    CHECK_THROWS_AS(parse_brat_config("{ \"ssc32\": "), ConfigError);
  }
}

TEST_CASE("a config file error names the file", "[pi][config]") {
  CHECK_THROWS_WITH(load_brat_config("/nonexistent/brat.json"),
                    Catch::Contains("/nonexistent/brat.json"));
}

TEST_CASE("mapping follows direction and offset and round-trips", "[pi][config]") {
  JointConfig mirrored;
  mirrored.direction = -1;
  mirrored.offset_us = 40;
  // pulse = 1500 - (logical - 1500) + 40
  CHECK(logical_to_pulse(mirrored, 1500) == 1540);
  CHECK(logical_to_pulse(mirrored, 1700) == 1340);
  CHECK(logical_to_pulse(mirrored, 1000) == 2040);
  CHECK(pulse_to_logical(mirrored, 1340) == 1700);

  JointConfig straight;
  straight.offset_us = -25;
  CHECK(logical_to_pulse(straight, 1600) == 1575);
  CHECK(pulse_to_logical(straight, 1575) == 1600);

  for (const JointConfig& j : {mirrored, straight}) {
    for (int logical = 900; logical <= 2100; logical += 10) {
      CHECK(pulse_to_logical(j, logical_to_pulse(j, logical)) == logical);
    }
  }
}

TEST_CASE("mapping clamps the channel pulse to the SSC-32 range", "[pi][config]") {
  JointConfig j;
  j.offset_us = 300;
  CHECK(logical_to_pulse(j, 2400) == 2500);
  j.direction = -1;
  j.offset_us = -300;
  CHECK(logical_to_pulse(j, 2400) == 500);
}
