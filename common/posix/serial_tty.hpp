#pragma once
// One way to set up a serial port for the project's links: raw 8N1, no flow control, no modem
// control, reads that never block (VMIN = VTIME = 0), at any baud rate. Rates with a Bxxx constant go
// through termios; others (250000, the host link's default) through termios2's BOTHER, which
// qemu-arm does not translate: a standard rate keeps working under emulation.
#include <cstdint>
#include <string>

namespace gaitlab::posix {

// Sets the tty behind `fd` up as above and discards input that arrived before (a board's boot
// chatter, heartbeats an emulator queued while no host listened). Returns 0 or the errno of the
// failing call: ENOTTY when `fd` is not a tty, EINVAL for a baud of 0.
[[nodiscard]] int set_raw_8n1(int fd, uint32_t baud);

// The output baud rate the kernel holds for the tty behind `fd`, or 0 when it cannot be read.
uint32_t read_baud(int fd);

// Opens `path` read-write, non-blocking, close-on-exec and not as a controlling terminal, then
// set_raw_8n1. Returns the descriptor; throws std::runtime_error naming the path, the baud rate and
// the reason.
int open_raw_tty(const std::string& path, uint32_t baud);

}  // namespace gaitlab::posix
