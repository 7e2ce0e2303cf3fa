// The console's sender id on cadre/commands: stable across runs, unique among the consoles that
// run at once on one host. cadre-reorgd keeps one record per sender id until it has been silent
// for --sender-expiry-s, so an id per run (the old console/<id>/<pid>-<time>) grew its sender
// table by one per run; a stable id with a new incarnation per run (the UTC ms at start,
// cadre/bridge/sender.hpp next_incarnation) holds one. Two consoles running at once must not
// share an id (each would refuse the other's incarnation in turn, and a command applied under one
// incarnation but not yet acknowledged would be sent again under the next), so each run holds an
// flock on a lock file named after its id for its whole life:
//
//   auto id = ConsoleId::acquire(console_lock_dir(), default_console_id(current_user(), current_host()),
//   false);
//   // id->id(): "console/alice@laptop", or "console/alice@laptop/2" while the first runs, ...
//   auto mine = ConsoleId::acquire(dir, "console/ops", true);   // exactly that, or kConflict
//
// The lock dies with the process (kill -9 included), so the next run takes the id again.
// Errors: kConflict (an exact id in use, or all kMaxSlots slots), kIo (the lock folder), kInvalidInput
// (an id that is empty, too long or has control characters).
// Thread-safety: none needed (a ConsoleId is one process's).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "cadre/common/error.hpp"

namespace cadre::console {

inline constexpr std::size_t kMaxSlots = 16;  // consoles of one user on one host at once

// "console/<user>@<host>" (empty parts become "unknown").
[[nodiscard]] std::string default_console_id(std::string_view user, std::string_view host);
[[nodiscard]] std::string current_user();  // the effective user's name, else $USER, else the uid
[[nodiscard]] std::string current_host();  // gethostname(), else "localhost"
// $XDG_RUNTIME_DIR/cadre when XDG_RUNTIME_DIR is set, else /tmp/cadre-console-<uid> (locks only,
// no state; a folder that another user owns is refused by acquire()).
[[nodiscard]] std::string console_lock_dir();

class ConsoleId {
 public:
  // exact: `base` or kConflict. Else the first free of `base`, `base`/2, ..., `base`/kMaxSlots.
  [[nodiscard]] static Result<ConsoleId> acquire(const std::string& lock_dir, const std::string& base,
                                                 bool exact);
  ConsoleId(ConsoleId&& other) noexcept;
  ConsoleId& operator=(ConsoleId&& other) noexcept;
  ConsoleId(const ConsoleId&) = delete;
  ConsoleId& operator=(const ConsoleId&) = delete;
  ~ConsoleId();

  [[nodiscard]] const std::string& id() const { return id_; }
  [[nodiscard]] const std::string& lock_file() const { return lock_file_; }

 private:
  ConsoleId(std::string id, std::string lock_file, int fd)
      : id_(std::move(id)), lock_file_(std::move(lock_file)), fd_(fd) {}
  std::string id_;
  std::string lock_file_;
  int fd_ = -1;
};

}  // namespace cadre::console
