// hostd's configuration reader (host/app/train_config.cpp over host/config/config_fields.hpp) on
// arbitrary text. The first byte picks the learner, the task, whether --preset is given and which
// entry point reads the text: load_train_config (a --config file, read from disk as hostd reads it)
// or train_config_from_json (a run's config.json on --resume and eval). The only failure either may
// report is ConfigError, hostd's clear exit 2; anything else thrown is a finding. A configuration
// that loads must survive what hostd does with it: written to config.json and read back, it is the
// same configuration.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "host/app/train_config.hpp"
#include "host/config/config_error.hpp"
#include "tests/fuzz/fuzz_check.hpp"

namespace {

namespace host = gaitlab::host;
namespace fs = std::filesystem;

// One scratch file per process, rewritten for every input (libFuzzer runs inputs one at a time).
const fs::path& scratch_file() {
  static const fs::path path = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string templ = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") +
                        "/gaitlab-fuzz-config-XXXXXX";
    const int fd = mkstemp(templ.data());
    GAITLAB_FUZZ_CHECK(fd >= 0);
    close(fd);
    std::atexit([] { std::remove(scratch_file().c_str()); });
    return fs::path(templ);
  }();
  return path;
}

// What hostd does with a configuration it accepted: config.json, read back on --resume.
void check_round_trip(const host::TrainConfig& c) {
  const nlohmann::json written = host::to_json(c);
  try {
    GAITLAB_FUZZ_CHECK(host::to_json(host::train_config_from_json(written)) == written);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "config.json of an accepted config: %s\n%s\n", e.what(), written.dump().c_str());
    gaitlab::fuzz::fail("an accepted configuration does not read back", __FILE__, __LINE__);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0];
  const std::string& learner = host::kLearners[mode % host::kLearners.size()];
  const std::string& task = host::kTasks[(mode >> 2) % host::kTasks.size()];
  const std::optional<std::string> preset =
      (mode & 0x10) != 0 ? std::optional<std::string>("walker") : std::nullopt;
  const bool resume_path = (mode & 0x20) != 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::optional<host::TrainConfig> loaded;
  try {
    if (resume_path) {
      // hostd parses config.json itself (a parse error there is the run store's to report).
      const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
      if (j.is_discarded()) return 0;
      loaded = host::train_config_from_json(j);
    } else {
      {
        std::ofstream out(scratch_file(), std::ios::binary | std::ios::trunc);
        out << text;
        GAITLAB_FUZZ_CHECK(out.good());
      }
      loaded = host::load_train_config(scratch_file(), preset, learner, task);
    }
  } catch (const host::ConfigError& e) {
    GAITLAB_FUZZ_CHECK(e.what()[0] != '\0');
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a ConfigError: %s\n", e.what());
    gaitlab::fuzz::fail("the reader threw something other than ConfigError", __FILE__, __LINE__);
  }
  if (loaded) check_round_trip(*loaded);
  return 0;
}
