// Byte transports for the ARCOS link, behind one small interface: a file descriptor (socketpair,
// pty, anything), a serial port (termios 9600 8N1 raw) and TCP (`host:port`, MobileSim/AMRISim on
// 8101). Thin RAII wrappers; every POSIX failure goes through posix_error() (errno kept in the
// message) and comes back as a cadre::Error with kIo.
//
//   auto t = open_transport("/dev/ttyS0");              // serial, 9600 baud
//   auto t = open_transport("localhost:8101");          // TCP (a ':' means host:port)
//   auto n = (*t)->read(buf, Millis{20});               // 0: nothing within the timeout
//   (*t)->write(frame);
//
// Facts (notes §1.1): 9600 8N1 raw, no flow control, VMIN = VTIME = 0; p2os's baud fallback order
// 9600, 38400, 19200, 115200, 57600 (kBaudFallback; the driver walks it when SYNC0 goes
// unanswered on a serial port). read() reports end of stream (peer closed, pty hung up) as kIo.
// Thread-safety: a transport belongs to one thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "cadre/arcos/time.hpp"
#include "cadre/common/error.hpp"

namespace cadre::arcos {

inline constexpr std::array<int, 5> kBaudFallback{9600, 38400, 19200, 115200, 57600};

// The one seam from errno to cadre::Error.
[[nodiscard]] std::unexpected<Error> posix_error(std::string_view what);

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }
  [[nodiscard]] int get() const { return fd_; }
  [[nodiscard]] bool valid() const { return fd_ >= 0; }
  int release();
  void reset(int fd = -1);

 private:
  int fd_ = -1;
};

// A connected pair of AF_UNIX stream sockets, for tests.
struct FdPair {
  UniqueFd a, b;
};
[[nodiscard]] Result<FdPair> make_socketpair();
[[nodiscard]] Result<void> set_nonblocking(int fd);

class Transport {
 public:
  virtual ~Transport() = default;
  // Waits up to `timeout` for data, then reads what is there (at most buf.size()). 0: timeout.
  [[nodiscard]] virtual Result<std::size_t> read(std::span<std::uint8_t> buf, Millis timeout) = 0;
  // Writes all of `bytes` (waiting up to 1 s for room) or fails.
  [[nodiscard]] virtual Result<void> write(std::span<const std::uint8_t> bytes) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
  [[nodiscard]] virtual bool is_serial() const { return false; }
  [[nodiscard]] virtual Result<void> set_baud(int baud);
};

class FdTransport : public Transport {
 public:
  // Takes ownership; makes the descriptor non-blocking.
  FdTransport(UniqueFd fd, std::string name);
  [[nodiscard]] Result<std::size_t> read(std::span<std::uint8_t> buf, Millis timeout) override;
  [[nodiscard]] Result<void> write(std::span<const std::uint8_t> bytes) override;
  [[nodiscard]] std::string describe() const override { return name_; }
  [[nodiscard]] int fd() const { return fd_.get(); }

 private:
  UniqueFd fd_;
  std::string name_;
};

class SerialTransport final : public FdTransport {
 public:
  // Opens `path` (a tty or a pty slave), raw 8N1, no flow control, at `baud`.
  [[nodiscard]] static Result<std::unique_ptr<SerialTransport>> open(const std::string& path, int baud = 9600);
  [[nodiscard]] bool is_serial() const override { return true; }
  [[nodiscard]] Result<void> set_baud(int baud) override;
  [[nodiscard]] int baud() const { return baud_; }

 private:
  SerialTransport(UniqueFd fd, std::string name) : FdTransport(std::move(fd), std::move(name)) {}
  int baud_ = 9600;
};

// Connects to `host:port` (numeric or resolvable host), TCP_NODELAY on.
[[nodiscard]] Result<std::unique_ptr<FdTransport>> open_tcp(std::string_view host_port);

// `host:port` -> TCP, anything else -> a serial device at `baud`.
[[nodiscard]] Result<std::unique_ptr<Transport>> open_transport(const std::string& spec, int baud = 9600);

}  // namespace cadre::arcos
