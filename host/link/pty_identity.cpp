#include "host/link/pty_identity.hpp"

#include <climits>
#include <cstdlib>

#include "host/link/robot.hpp"

namespace gaitlab::host {

namespace {

bool same_time(const timespec& a, const timespec& b) { return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec; }

std::optional<std::string> resolved(const std::string& path) {
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf) == nullptr) return std::nullopt;
  return std::string(buf);
}

}  // namespace

std::optional<PtyIdentity> pty_identity(const std::string& port) {
  const std::optional<std::string> target = resolved(port);
  if (!target || target->rfind("/dev/pts/", 0) != 0) return std::nullopt;
  struct stat link {};
  struct stat node {};
  if (::lstat(port.c_str(), &link) != 0 || ::stat(target->c_str(), &node) != 0) return std::nullopt;
  PtyIdentity id;
  id.target = *target;
  id.via_link = S_ISLNK(link.st_mode);
  id.link_dev = link.st_dev;
  id.link_ino = link.st_ino;
  id.link_ctime = link.st_ctim;
  id.target_ctime = node.st_ctim;
  return id;
}

void require_same_pty(const std::string& port, const PtyIdentity& first) {
  const std::optional<PtyIdentity> now = pty_identity(port);
  if (!now) return;  // gone, or no longer a pty: opening it fails or finds what is there now
  const bool link_recreated = now->via_link != first.via_link ||
                              (first.via_link && (now->link_dev != first.link_dev || now->link_ino != first.link_ino ||
                                                  !same_time(now->link_ctime, first.link_ctime)));
  if (link_recreated) return;  // a replug: whoever made the link made it again
  if (now->target == first.target && same_time(now->target_ctime, first.target_ctime)) return;
  throw LinkError(port + " leads to " + now->target + ", which is no longer the pty it was: the program that "
                  "held it has gone and another program's pty took its number (not re-opened)");
}

}  // namespace gaitlab::host
