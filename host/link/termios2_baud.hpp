#pragma once
// termios2 access kept behind plain functions: <asm/termbits.h> redefines struct termios and the
// B* constants of <termios.h>, so only termios2_baud.cpp may include it.
#include <cstdint>

namespace gaitlab::host {

// Puts the tty behind `fd` in raw 8N1 mode without flow control, VMIN = VTIME = 0, at any baud rate
// (BOTHER), then discards input that arrived before. Returns 0 or the errno of the failing ioctl.
int set_raw_8n1_termios2(int fd, uint32_t baud);

// The output baud rate the kernel holds for the tty behind `fd`, or 0 when TCGETS2 fails.
uint32_t read_baud_termios2(int fd);

}  // namespace gaitlab::host
