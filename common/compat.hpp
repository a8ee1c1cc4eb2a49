#pragma once
// Portability shims for code that must build with avr-g++ 5.4 (-std=gnu++14, no STL) and with the
// host's C++20 compilers alike.
#include <stddef.h>
#include <stdint.h>

// [[nodiscard]] is C++17; GCC's attribute means the same on every compiler we use.
#define GAITLAB_NODISCARD __attribute__((warn_unused_result))
