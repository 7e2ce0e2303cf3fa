// A pseudo-terminal pair so the driver can open a "serial port" that the emulator answers.
//
//   auto pty = open_pty_pair();
//   robot.attach(std::move(pty->master));
//   BaseDriver base(cfg, [path = pty->slave_path] { return arcos::open_transport(path); });
//
// posix_openpt + grantpt + unlockpt; the slave is opened once, set raw (no echo, no line
// editing) and kept open in `slave_keepalive`, so the driver closing and reopening the device
// (link recovery) never hangs up the master. Thread-safety: plain values.
#pragma once

#include <string>

#include "cadre/arcos/transport.hpp"

namespace cadre::p3at_emulator {

struct PtyPair {
  arcos::UniqueFd master;
  arcos::UniqueFd slave_keepalive;
  std::string slave_path;
};

[[nodiscard]] Result<PtyPair> open_pty_pair();

}  // namespace cadre::p3at_emulator
