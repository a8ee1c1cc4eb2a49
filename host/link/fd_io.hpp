#pragma once
// poll()-based timed reads and complete writes on a file descriptor, shared by the transports:
// both the serial port and the socket are plain descriptors underneath Asio.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace gaitlab::host::detail {

enum class FdKind { Tty, Socket };

// Throws LinkError("<what>: ...") on hang-up, EOF or an I/O error.
size_t fd_read_some(int fd, uint8_t* buf, size_t cap, std::chrono::milliseconds timeout,
                    const std::string& what);
void fd_write_all(int fd, FdKind kind, const uint8_t* data, size_t len, const std::string& what);

}  // namespace gaitlab::host::detail
