#include "cadre/p3at_emulator/pty.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <array>

namespace cadre::p3at_emulator {

Result<PtyPair> open_pty_pair() {
  PtyPair p;
  p.master.reset(::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC));
  if (!p.master.valid()) return arcos::posix_error("posix_openpt");
  if (::grantpt(p.master.get()) != 0) return arcos::posix_error("grantpt");
  if (::unlockpt(p.master.get()) != 0) return arcos::posix_error("unlockpt");
  std::array<char, 128> name{};
  if (::ptsname_r(p.master.get(), name.data(), name.size()) != 0) return arcos::posix_error("ptsname_r");
  p.slave_path = name.data();
  p.slave_keepalive.reset(::open(p.slave_path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC));
  if (!p.slave_keepalive.valid()) return arcos::posix_error("open " + p.slave_path);
  termios tio{};
  if (::tcgetattr(p.slave_keepalive.get(), &tio) != 0) return arcos::posix_error("tcgetattr " + p.slave_path);
  ::cfmakeraw(&tio);
  if (::tcsetattr(p.slave_keepalive.get(), TCSANOW, &tio) != 0) return arcos::posix_error("tcsetattr " + p.slave_path);
  return p;
}

}  // namespace cadre::p3at_emulator
