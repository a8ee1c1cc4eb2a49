// The firmware under a flood (issue 10, item 2) and the board's own watchdog (item 1).
#include <catch2/catch.hpp>

#include "tests/hil/hil_support.hpp"

using namespace gaitlab::test;
