#pragma once
// Which pty a port path named when hostd first opened it, so that a re-open after the link was lost
// does not talk to someone else's pty. A pty is not a cable: once the program holding its master
// dies (an emulator killed with SIGKILL leaves its symlink behind), the kernel hands its number
// /dev/pts/N to the next pty opened anywhere on the machine, and the stale link then leads into
// another program's session. A program that really replugs (gaitlab-faultlink, a restarted
// gaitlab-emu) re-creates its link, which tells the two apart. Real serial devices are not affected.
#include <sys/stat.h>

#include <optional>
#include <string>

namespace gaitlab::host {

struct PtyIdentity {
  std::string target;        // the /dev/pts/N the path led to
  bool via_link = false;     // the path was a symlink (what gaitlab-emu --pty creates)
  dev_t link_dev = 0;        // the symlink itself: re-created by a replug
  ino_t link_ino = 0;
  timespec link_ctime{};
  timespec target_ctime{};   // the pty node: a new pty under the same number is a new node
};

// The identity of `port` when it leads to a pty; nullopt for anything else (or a path that fails).
std::optional<PtyIdentity> pty_identity(const std::string& port);

// Throws LinkError when `port` still is the link it was but leads to a different pty than `first`.
void require_same_pty(const std::string& port, const PtyIdentity& first);

}  // namespace gaitlab::host
