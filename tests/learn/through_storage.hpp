#pragma once
// A checkpoint as a resume gets it back from a run directory, without the files: the JSON through
// text, its binary values (replay records) through the sidecar's bytes. What a learner's restore
// meets, so its round trip covers serialisation too.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "host/learn/blob.hpp"

namespace gaitlab::test {

inline nlohmann::json through_storage(const nlohmann::json& state) {
  const host::SplitCheckpoint split = host::split_blobs(state, 0);
  std::vector<uint8_t> sidecar;
  for (const auto& blob : split.blobs) sidecar.insert(sidecar.end(), blob.data, blob.data + blob.size);
  return host::join_blobs(nlohmann::json::parse(split.text.dump()), sidecar.data(), sidecar.size(), "memory");
}

}  // namespace gaitlab::test
