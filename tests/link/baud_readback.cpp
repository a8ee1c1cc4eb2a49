// The test's own termios2 readback, independent of the code under test; isolated because
// <asm/termbits.h> clashes with <termios.h>.
#include <asm/termbits.h>
#include <sys/ioctl.h>

#include <cstdint>

namespace gaitlab::test {

uint32_t output_baud_of(int fd) {
  struct termios2 tio {};
  if (ioctl(fd, TCGETS2, &tio) != 0) return 0;
  return (tio.c_cflag & CBAUD) == BOTHER ? tio.c_ospeed : 0;
}

}  // namespace gaitlab::test
