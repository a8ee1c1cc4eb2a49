// pty_identity / require_same_pty: a stale symlink to a recycled /dev/pts/N is refused, a replug
// (the link made again) and the same pty are not.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "host/link/pty_identity.hpp"
#include "host/link/robot.hpp"
#include "tests/link/raw_pty.hpp"

namespace fs = std::filesystem;
using namespace gaitlab::host;
using Pty = gaitlab::test::RawPty;

namespace {

fs::path scratch_link(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("gaitlab-pty-identity-" + name + "-" + std::to_string(::getpid()));
  fs::remove(p);
  return p;
}

}  // namespace

TEST_CASE("a symlink to a pty is that pty's identity, and only ptys have one") {
  Pty pty;
  const fs::path link = scratch_link("ident");
  fs::create_symlink(pty.name, link);
  const auto id = pty_identity(link.string());
  REQUIRE(id);
  CHECK(id->target == fs::canonical(pty.name).string());
  CHECK(id->via_link);
  CHECK(pty_identity(pty.name)->via_link == false);
  CHECK_FALSE(pty_identity("/dev/null"));
  CHECK_FALSE(pty_identity(link.string() + "-missing"));
  CHECK_NOTHROW(require_same_pty(link.string(), *id));  // nothing changed
  fs::remove(link);
}

TEST_CASE("the same link leading to a new pty under the old number is refused, naming the link") {
  Pty pty;
  const fs::path link = scratch_link("stale");
  fs::create_symlink(pty.name, link);
  PtyIdentity first = *pty_identity(link.string());
  // What a new pty under the same number looks like from here: a node created at another time.
  first.target_ctime.tv_sec -= 10;
  CHECK_THROWS_AS(require_same_pty(link.string(), first), LinkError);
  CHECK_THROWS_WITH(require_same_pty(link.string(), first),
                    Catch::Contains(link.string()) && Catch::Contains("no longer the pty it was"));
  fs::remove(link);
}

TEST_CASE("a link made again (a replug) may lead to any pty") {
  Pty before;
  const fs::path link = scratch_link("replug");
  fs::create_symlink(before.name, link);
  const PtyIdentity first = *pty_identity(link.string());
  Pty after;
  const fs::path fresh = scratch_link("replug-new");
  fs::create_symlink(after.name, fresh);
  fs::rename(fresh, link);  // as PtyPort makes its link: a new inode in the old one's place
  CHECK_NOTHROW(require_same_pty(link.string(), first));
  fs::remove(link);
}
