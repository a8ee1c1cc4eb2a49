// docs/protocol.md's hex examples are what the encoder produces, byte for byte, and cover every type.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "tests/protocol/examples.hpp"
#include "tests/protocol/helpers.hpp"

namespace proto = gaitlab::proto;
using proto::test::Bytes;

namespace {

struct DocBlock {
  uint8_t seq;
  Bytes bytes;
  std::string preface;  // the text between the previous block and this one
};

std::map<std::string, DocBlock> read_doc_examples() {
  std::ifstream in(GAITLAB_SOURCE_DIR "/docs/protocol.md");
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::regex block(R"(```hex example=(\w+) seq=(\d+)\n([^`]*)```)");
  std::map<std::string, DocBlock> blocks;
  size_t prev_end = 0;
  for (auto it = std::sregex_iterator(doc.begin(), doc.end(), block); it != std::sregex_iterator();
       ++it) {
    const auto& m = *it;
    DocBlock b;
    const int seq = std::stoi(m[2].str());
    REQUIRE(seq >= 0);
    REQUIRE(seq <= 255);
    b.seq = static_cast<uint8_t>(seq);
    std::istringstream hex(m[3].str());
    std::string tok;
    while (hex >> tok) {
      INFO("example " << m[1].str() << " token '" << tok << "'");
      REQUIRE(tok.size() == 2);
      REQUIRE(tok.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos);
      b.bytes.push_back(static_cast<uint8_t>(std::stoul(tok, nullptr, 16)));
    }
    const size_t start = static_cast<size_t>(m.position(0));
    b.preface = doc.substr(prev_end, start - prev_end);
    prev_end = start + static_cast<size_t>(m.length(0));
    INFO("example " << m[1].str());
    REQUIRE(blocks.emplace(m[1].str(), b).second);  // names are unique
  }
  return blocks;
}

}  // namespace

TEST_CASE("every documented hex example equals the encoder's bytes") {
  const auto blocks = read_doc_examples();
  const auto examples = proto::examples::all();
  REQUIRE(!blocks.empty());
  std::set<std::string> known;
  for (const auto& ex : examples) {
    known.insert(ex.name);
    INFO("example " << ex.name);
    const auto it = blocks.find(ex.name);
    REQUIRE(it != blocks.end());
    CHECK(it->second.seq == ex.seq);
    CHECK(it->second.bytes == ex.encode());
  }
  for (const auto& [name, block] : blocks) {
    INFO("documented example " << name << " has no message in tests/protocol/examples.hpp");
    CHECK(known.count(name) == 1);
  }
}

TEST_CASE("every message type has a documented example introduced by its field values") {
  const auto blocks = read_doc_examples();
  std::set<proto::MsgType> covered;
  for (const auto& ex : proto::examples::all()) {
    const auto it = blocks.find(ex.name);
    if (it == blocks.end()) continue;
    covered.insert(ex.type);
    // The line listing the field values starts with the message's name, e.g. "HELLO: ...".
    const std::string name = proto::msg_type_name(ex.type);
    INFO("example " << ex.name);
    CHECK(it->second.preface.find("\n" + name) != std::string::npos);
    CHECK(it->second.preface.find("seq=" + std::to_string(ex.seq)) != std::string::npos);
  }
  for (uint8_t t = 1; t < proto::kMsgTypeCount; ++t) {
    INFO("type " << proto::msg_type_name(static_cast<proto::MsgType>(t)));
    CHECK(covered.count(static_cast<proto::MsgType>(t)) == 1);
  }
}

TEST_CASE("every documented hex example is received as one valid frame of its type") {
  const auto blocks = read_doc_examples();
  for (const auto& ex : proto::examples::all()) {
    const auto it = blocks.find(ex.name);
    if (it == blocks.end()) continue;
    INFO("example " << ex.name);
    proto::FrameReceiver rx;
    const auto frames = proto::test::feed(rx, it->second.bytes);
    REQUIRE(frames.size() == 1);
    CHECK(frames[0].header.type == ex.type);
    CHECK(frames[0].header.seq == it->second.seq);
    CHECK(frames[0].header.version == proto::kProtocolVersion);
  }
}

TEST_CASE("the documented schema hash and crc seeds match the code") {
  std::ifstream in(GAITLAB_SOURCE_DIR "/docs/protocol.md");
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  char hash[32];
  std::snprintf(hash, sizeof hash, "kSchemaHash = 0x%08X", static_cast<unsigned>(proto::kSchemaHash));
  CHECK(doc.find(hash) != std::string::npos);
  for (uint8_t t = 1; t < proto::kMsgTypeCount; ++t) {
    const auto type = static_cast<proto::MsgType>(t);
    char row[64];
    std::snprintf(row, sizeof row, "| %u | %s | 0x%02X |", t, proto::msg_type_name(type),
                  proto::crc_seed(type));
    INFO("seed row " << row);
    CHECK(doc.find(row) != std::string::npos);
  }
}

namespace {

// A scalar ("u16") or a fixed-size array of one ("u8[8]": eight u8s, one field in the table).
size_t field_size(const std::string& type) {
  const size_t bracket = type.find('[');
  if (bracket != std::string::npos) {
    const std::string count = type.substr(bracket + 1, type.size() - bracket - 2);
    INFO("field type " << type);
    REQUIRE(type.back() == ']');
    REQUIRE(!count.empty());
    REQUIRE(count.find_first_not_of("0123456789") == std::string::npos);
    return field_size(type.substr(0, bracket)) * std::stoul(count);
  }
  if (type == "u8" || type == "i8") return 1;
  if (type == "u16" || type == "i16") return 2;
  if (type == "u32" || type == "i32") return 4;
  FAIL("unknown field type " << type);
  return 0;
}

}  // namespace

TEST_CASE("the documented field tables match the schema of every message") {
  std::ifstream in(GAITLAB_SOURCE_DIR "/docs/protocol.md");
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::regex row(R"(\n\| (\d+) \| ([ui]\d+(?:\[\d+\])?) \| `(\w+)` \|)");
  for (uint8_t t = 1; t < proto::kMsgTypeCount; ++t) {
    const std::string name = proto::msg_type_name(static_cast<proto::MsgType>(t));
    INFO("message " << name);
    const std::string heading = "### " + name + " (type " + std::to_string(t) + ",";
    const size_t at = doc.find(heading);
    REQUIRE(at != std::string::npos);
    const size_t end = doc.find("\n#", at + heading.size());
    const std::string section = doc.substr(at, end - at);

    // The fields before any counted array, with their offsets, as the schema string declares them.
    std::vector<std::string> want;
    std::istringstream schema(proto::kMessageSchema[t]);
    std::string tok;
    schema >> tok;  // the message name
    size_t offset = 0;
    bool counted = false;
    while (schema >> tok) {
      if (tok[0] == '[') {
        counted = true;
        break;
      }
      const size_t colon = tok.find(':');
      want.push_back(std::to_string(offset) + " " + tok.substr(0, colon) + " " + tok.substr(colon + 1));
      offset += field_size(tok.substr(0, colon));
    }
    std::vector<std::string> got;
    for (auto it = std::sregex_iterator(section.begin(), section.end(), row);
         it != std::sregex_iterator(); ++it) {
      got.push_back((*it)[1].str() + " " + (*it)[2].str() + " " + (*it)[3].str());
    }
    CHECK(got == want);
    // The heading states the fixed size, followed by the per-element size for counted arrays.
    const std::string size = ", " + std::to_string(offset) + (counted ? " + " : " byte");
    CHECK(section.substr(0, section.find('\n')).find(size) != std::string::npos);
  }
}
