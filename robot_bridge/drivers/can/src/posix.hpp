// Private: the one place POSIX failures become cadre::Error, and an owning fd.
#pragma once

#include <cerrno>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <unistd.h>

#include "cadre/common/error.hpp"

namespace cadre::can::detail {

// "EAFNOSUPPORT: Address family not supported by protocol"
inline std::string errno_text(int err) {
  const char* name = ::strerrorname_np(err);
  return fmt::format("{}: {}", name != nullptr ? name : "errno " + std::to_string(err), std::strerror(err));
}

// `return posix_fail("send on {}", name);` right after the failed call (reads errno).
template <typename... Args>
[[nodiscard]] std::unexpected<Error> posix_fail(fmt::format_string<Args...> what, Args&&... args) {
  const int err = errno;
  return std::unexpected(Error{ErrorCode::kIo, fmt::format("{} failed ({})",
                                                           fmt::format(what, std::forward<Args>(args)...),
                                                           errno_text(err))});
}

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  UniqueFd(UniqueFd&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) {
      reset();
      fd_ = std::exchange(o.fd_, -1);
    }
    return *this;
  }
  ~UniqueFd() { reset(); }
  [[nodiscard]] int get() const { return fd_; }
  [[nodiscard]] int release() { return std::exchange(fd_, -1); }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

}  // namespace cadre::can::detail
