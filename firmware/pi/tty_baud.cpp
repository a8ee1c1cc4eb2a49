// termios2 lives in <asm/termbits.h>, whose struct termios clashes with glibc's <termios.h>: this
// file includes only the kernel's view, so byte_link.cpp can keep the glibc one.
#include <asm/termbits.h>
#include <sys/ioctl.h>

namespace gaitlab::pi::detail {

// Sets an arbitrary input and output rate (250000 for the host link) on an already raw tty.
bool set_custom_baud(int fd, int baud) {
  struct termios2 tio {};
  if (ioctl(fd, TCGETS2, &tio) != 0) return false;
  tio.c_cflag &= ~static_cast<tcflag_t>(CBAUD | (CBAUD << IBSHIFT));
  tio.c_cflag |= BOTHER | (BOTHER << IBSHIFT);
  tio.c_ispeed = static_cast<speed_t>(baud);
  tio.c_ospeed = static_cast<speed_t>(baud);
  return ioctl(fd, TCSETS2, &tio) == 0;
}

}  // namespace gaitlab::pi::detail
