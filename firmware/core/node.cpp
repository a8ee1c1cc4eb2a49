#include "firmware/core/node.hpp"
// Implemented by the node-core work; see node.hpp.
