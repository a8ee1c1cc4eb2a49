#pragma once
// termios2 behind plain functions: <asm/termbits.h> redefines struct termios and the B* constants of
// <termios.h>, so only termios2_baud.cpp may include it. Internal to serial_tty.cpp.
#include <cstdint>

namespace gaitlab::posix::detail {

// Sets input and output rate to `baud` (BOTHER) on a tty already set up through termios; 0 or errno.
int set_termios2_baud(int fd, uint32_t baud);

// The output rate TCGETS2 reports, or 0 when it fails.
uint32_t termios2_output_baud(int fd);

}  // namespace gaitlab::posix::detail
