#include "cadre/arcos/transport.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace cadre::arcos {

std::unexpected<Error> posix_error(std::string_view what) {
  const int e = errno;
  return std::unexpected(Error{ErrorCode::kIo, fmt::format("{}: {} (errno {})", what, std::strerror(e), e)});
}

UniqueFd& UniqueFd::operator=(UniqueFd&& o) noexcept {
  if (this != &o) reset(o.release());
  return *this;
}
int UniqueFd::release() {
  const int fd = fd_;
  fd_ = -1;
  return fd;
}
void UniqueFd::reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

Result<void> set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) return posix_error("fcntl(O_NONBLOCK)");
  return {};
}

Result<FdPair> make_socketpair() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) return posix_error("socketpair");
  return FdPair{UniqueFd(fds[0]), UniqueFd(fds[1])};
}

Result<void> Transport::set_baud(int) {
  return fail(ErrorCode::kConflict, "{} has no baud rate", describe());
}

FdTransport::FdTransport(UniqueFd fd, std::string name) : fd_(std::move(fd)), name_(std::move(name)) {
  CADRE_EXPECTS(fd_.valid());
  (void)set_nonblocking(fd_.get());   // a blocking fd still works: poll() guards every read
}

Result<std::size_t> FdTransport::read(std::span<std::uint8_t> buf, Millis timeout) {
  pollfd p{fd_.get(), POLLIN, 0};
  int rc;
  do {
    rc = ::poll(&p, 1, static_cast<int>(timeout.count()));
  } while (rc < 0 && errno == EINTR);
  if (rc < 0) return posix_error(fmt::format("poll {}", name_));
  if (rc == 0) return std::size_t{0};
  ssize_t n;
  do {
    n = ::read(fd_.get(), buf.data(), buf.size());
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return std::size_t{0};
    return posix_error(fmt::format("read {}", name_));
  }
  if (n == 0) return fail(ErrorCode::kIo, "read {}: end of stream (peer closed)", name_);
  return static_cast<std::size_t>(n);
}

Result<void> FdTransport::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    // send(MSG_NOSIGNAL) on sockets: a closed peer is an error value, not SIGPIPE.
    ssize_t n = ::send(fd_.get(), bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == ENOTSOCK) n = ::write(fd_.get(), bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd_.get(), POLLOUT, 0};
      const int rc = ::poll(&p, 1, 1000);
      if (rc < 0 && errno != EINTR) return posix_error(fmt::format("poll {}", name_));
      if (rc == 0) return fail(ErrorCode::kIo, "write {}: no room for 1 s", name_);
      continue;
    }
    return posix_error(fmt::format("write {}", name_));
  }
  return {};
}

namespace {
Result<speed_t> baud_constant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    default: return fail(ErrorCode::kInvalidInput, "unsupported baud rate {}", baud);
  }
}
}  // namespace

Result<std::unique_ptr<SerialTransport>> SerialTransport::open(const std::string& path, int baud) {
  UniqueFd fd(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!fd.valid()) return posix_error(fmt::format("open {}", path));
  std::unique_ptr<SerialTransport> t(new SerialTransport(std::move(fd), path));
  if (auto r = t->set_baud(baud); !r) return std::unexpected(r.error());
  (void)::tcflush(t->fd(), TCIOFLUSH);   // step 1 of the handshake: flush input
  return t;
}

Result<void> SerialTransport::set_baud(int baud) {
  auto speed = baud_constant(baud);
  if (!speed) return std::unexpected(speed.error());
  termios tio{};
  if (::tcgetattr(fd(), &tio) != 0) return posix_error(fmt::format("tcgetattr {}", describe()));
  ::cfmakeraw(&tio);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CRTSCTS);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, *speed) != 0 || ::cfsetospeed(&tio, *speed) != 0) {
    return posix_error(fmt::format("cfsetspeed {} {}", describe(), baud));
  }
  if (::tcsetattr(fd(), TCSANOW, &tio) != 0) return posix_error(fmt::format("tcsetattr {}", describe()));
  baud_ = baud;
  return {};
}

Result<std::unique_ptr<FdTransport>> open_tcp(std::string_view host_port) {
  const auto colon = host_port.rfind(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == host_port.size()) {
    return fail(ErrorCode::kInvalidInput, "'{}' is not host:port", host_port);
  }
  const std::string host(host_port.substr(0, colon));
  const std::string port(host_port.substr(colon + 1));
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &res); rc != 0) {
    return fail(ErrorCode::kIo, "resolve {}: {}", host_port, ::gai_strerror(rc));
  }
  std::unique_ptr<addrinfo, decltype(&::freeaddrinfo)> guard(res, &::freeaddrinfo);
  Error last{ErrorCode::kIo, fmt::format("connect {}: no address", host_port)};
  for (addrinfo* a = res; a != nullptr; a = a->ai_next) {
    UniqueFd fd(::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol));
    if (!fd.valid()) {
      last = posix_error("socket").error();
      continue;
    }
    if (::connect(fd.get(), a->ai_addr, a->ai_addrlen) != 0) {
      last = posix_error(fmt::format("connect {}", host_port)).error();
      continue;
    }
    const int one = 1;
    (void)::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return std::make_unique<FdTransport>(std::move(fd), std::string(host_port));
  }
  return std::unexpected(last);
}

Result<std::unique_ptr<Transport>> open_transport(const std::string& spec, int baud) {
  if (spec.find(':') != std::string::npos) {
    auto t = open_tcp(spec);
    if (!t) return std::unexpected(t.error());
    return std::unique_ptr<Transport>(std::move(*t));
  }
  auto t = SerialTransport::open(spec, baud);
  if (!t) return std::unexpected(t.error());
  return std::unique_ptr<Transport>(std::move(*t));
}

}  // namespace cadre::arcos
