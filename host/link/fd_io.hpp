#pragma once
// poll()-based timed reads and complete writes on a file descriptor, shared by the transports:
// both the serial port and the socket are plain descriptors underneath Asio.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace gaitlab::host::detail {

enum class FdKind { Tty, Socket };

// Whether a read() that returned 0 after poll() said POLLIN means the port is gone. On a socket it
// does (the peer closed). A tty is read with VMIN = 0, so its read returns 0 when the input poll
// saw was flushed before the read (gaitlab-emu drops a stale backlog with tcflush): only a hang-up,
// which poll reports, ends it. Taking every 0 for EOF ended a run under load with "port gone".
bool zero_read_means_gone(int fd);

// Throws LinkError("<what>: ...") on hang-up, EOF or an I/O error.
size_t fd_read_some(int fd, uint8_t* buf, size_t cap, std::chrono::milliseconds timeout,
                    const std::string& what);
void fd_write_all(int fd, FdKind kind, const uint8_t* data, size_t len, const std::string& what);

}  // namespace gaitlab::host::detail
