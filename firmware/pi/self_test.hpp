#pragma once
// `brat-node --self-test`: checks, without hardware, that the real code paths work on this build
// (CI runs it under qemu-arm): the default config, the pulse mapping, the SSC-32 driver against an
// in-memory controller, and a HELLO/CAPABILITIES handshake through BratHal and the node core.
#include <string>

namespace gaitlab::pi {

// True when every check passed; otherwise `failure` names the first one that did not.
bool run_self_test(std::string& failure);

}  // namespace gaitlab::pi
