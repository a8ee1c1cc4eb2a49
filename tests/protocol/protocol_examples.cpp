// Prints the schema hash, every type's CRC seed and the hex example blocks of docs/protocol.md, so
// the document's numbers come from the code rather than from arithmetic by hand.
#include <cstdio>
#include <cstring>

#include "tests/protocol/examples.hpp"

int main(int argc, char** argv) {
  using namespace gaitlab::proto;
  if (argc > 1) {
    const bool help = std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0;
    std::fprintf(help ? stdout : stderr,
                 "Usage: protocol_examples\n"
                 "Prints the schema hash, each message type's CRC seed and the hex example blocks\n"
                 "that docs/protocol.md quotes (paste them there when a message changes).\n");
    return help ? 0 : 2;
  }
  std::printf("schema_hash 0x%08X\n", static_cast<unsigned>(kSchemaHash));
  std::printf("crc_check 0x%04X\n",
              crc16(reinterpret_cast<const uint8_t*>("123456789"), 9));
  for (uint8_t t = 1; t < kMsgTypeCount; ++t) {
    const auto type = static_cast<MsgType>(t);
    std::printf("| %u | %s | 0x%02X |\n", t, msg_type_name(type), crc_seed(type));
  }
  for (const auto& ex : examples::all()) {
    const auto bytes = ex.encode();
    std::printf("\n```hex example=%s seq=%u\n", ex.name.c_str(), ex.seq);
    for (size_t i = 0; i < bytes.size(); ++i) {
      std::printf("%02X%s", bytes[i], i + 1 == bytes.size() ? "\n" : " ");
    }
    std::printf("```\n");
  }
  return 0;
}
