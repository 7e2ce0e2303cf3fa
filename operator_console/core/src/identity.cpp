#include "cadre/console/identity.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <pwd.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>

#include <fmt/format.h>

#include "cadre/reorg/replicated.hpp"  // is_valid_source: what the service accepts as a sender id

namespace cadre::console {

namespace {

// A file name for an id, injective: bytes other than [A-Za-z0-9._@-] as %XX; a long one is
// shortened and keeps its FNV-1a hash.
std::string lock_name(std::string_view id) {
  std::string out;
  for (const char c : id) {
    const auto u = static_cast<unsigned char>(c);
    if ((u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || (u >= '0' && u <= '9') || c == '.' || c == '_' ||
        c == '@' || c == '-') {
      out.push_back(c);
    } else {
      out += fmt::format("%{:02X}", u);
    }
  }
  if (out.size() > 200) {
    std::uint64_t h = 14695981039346656037ull;
    for (const char c : id) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
    out = fmt::format("{}-{:016x}", out.substr(0, 150), h);
  }
  return out + ".lock";
}

Result<void> ensure_own_dir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
    const int e = errno;
    return fail(ErrorCode::kIo, "console lock folder '{}': cannot be created: {}", dir, std::strerror(e));
  }
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) {
    const int e = errno;
    return fail(ErrorCode::kIo, "console lock folder '{}': {}", dir, std::strerror(e));
  }
  if (!S_ISDIR(st.st_mode)) return fail(ErrorCode::kIo, "console lock folder '{}': not a directory", dir);
  if (st.st_uid != ::geteuid()) {
    return fail(ErrorCode::kIo, "console lock folder '{}': owned by uid {}, not by this user (uid {})", dir,
                st.st_uid, ::geteuid());
  }
  return {};
}

// -1 and errno EWOULDBLOCK when another process holds it.
int try_lock(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) return -1;
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    const int e = errno;
    ::close(fd);
    errno = e;
    return -1;
  }
  return fd;
}

}  // namespace

std::string default_console_id(std::string_view user, std::string_view host) {
  return fmt::format("console/{}@{}", user.empty() ? "unknown" : user, host.empty() ? "unknown" : host);
}

std::string current_user() {
  if (const passwd* pw = ::getpwuid(::geteuid());
      pw != nullptr && pw->pw_name != nullptr && *pw->pw_name != '\0') {
    return pw->pw_name;
  }
  if (const char* u = std::getenv("USER"); u != nullptr && *u != '\0') return u;
  return fmt::format("uid{}", ::geteuid());
}

std::string current_host() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0 || name[0] == '\0') return "localhost";
  return name;
}

std::string console_lock_dir() {
  if (const char* x = std::getenv("XDG_RUNTIME_DIR"); x != nullptr && *x == '/')
    return std::string{x} + "/cadre";
  return fmt::format("/tmp/cadre-console-{}", ::geteuid());
}

Result<ConsoleId> ConsoleId::acquire(const std::string& lock_dir, const std::string& base, bool exact) {
  if (!reorg::is_valid_source(base) || base.size() + 4 > reorg::kMaxSourceLength) {
    return fail(ErrorCode::kInvalidInput, "console id '{}': 1 to {} bytes and no control characters", base,
                reorg::kMaxSourceLength - 4);
  }
  if (auto ok = ensure_own_dir(lock_dir); !ok) return std::unexpected(ok.error());
  const std::size_t slots = exact ? 1 : kMaxSlots;
  for (std::size_t slot = 1; slot <= slots; ++slot) {
    std::string id = slot == 1 ? base : fmt::format("{}/{}", base, slot);
    std::string path = lock_dir + "/" + lock_name(id);
    const int fd = try_lock(path);
    if (fd >= 0) return ConsoleId{std::move(id), std::move(path), fd};
    if (errno != EWOULDBLOCK) {
      const int e = errno;
      return fail(ErrorCode::kIo, "console lock '{}': {}", path, std::strerror(e));
    }
  }
  if (exact) {
    return fail(ErrorCode::kConflict, "console id '{}' is in use by another cadre-console on this host",
                base);
  }
  return fail(ErrorCode::kConflict,
              "console ids '{}' to '{}/{}' are all in use on this host (pass --console-id)", base, base,
              kMaxSlots);
}

ConsoleId::ConsoleId(ConsoleId&& other) noexcept
    : id_(std::move(other.id_)), lock_file_(std::move(other.lock_file_)), fd_(std::exchange(other.fd_, -1)) {}

ConsoleId& ConsoleId::operator=(ConsoleId&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    id_ = std::move(other.id_);
    lock_file_ = std::move(other.lock_file_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

ConsoleId::~ConsoleId() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the file stays (unlinking it would race another run)
}

}  // namespace cadre::console
