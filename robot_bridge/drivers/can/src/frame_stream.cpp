// The frame I/O path shared by the CAN_RAW socket and the seqpacket pipe.
#include "cadre/can/frame_stream.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <array>
#include <cstring>

#include "cadre/can/frame.hpp"
#include "fd_frame_stream.hpp"
#include "posix.hpp"

namespace cadre::can {
namespace detail {

FdFrameStream::FdFrameStream(UniqueFd fd, std::string name, std::optional<StreamFilters> user_filters)
    : fd_(std::move(fd)), name_(std::move(name)), user_filters_(std::move(user_filters)) {}

Result<void> FdFrameStream::send(const can_frame& frame) {
  if (frame.len > kMaxDataLen) {
    return fail(ErrorCode::kInvalidInput, "send on {}: frame len {} exceeds {}", name_, frame.len, kMaxDataLen);
  }
  for (;;) {
    const ssize_t n = ::send(fd_.get(), &frame, sizeof frame, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(sizeof frame)) return {};
    if (n >= 0) return fail(ErrorCode::kIo, "send on {}: short write of {} bytes", name_, n);
    if (errno == EINTR) continue;
    if (errno == EPIPE || errno == ECONNRESET) {
      return fail(ErrorCode::kIo, "send on {}: the other end is closed", name_);
    }
    return posix_fail("send on {}", name_);
  }
}

bool FdFrameStream::wanted(const can_frame& f) const {
  if (!user_filters_) return true;  // the kernel has filtered already
  if (is_error_frame(f)) return passes_error_mask(user_filters_->error_mask, f);
  return passes_filters(user_filters_->filters, f);
}

Result<std::optional<can_frame>> FdFrameStream::receive(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    pollfd p{fd_.get(), POLLIN, 0};
    const int ready = ::poll(&p, 1, left.count() > 0 ? static_cast<int>(left.count()) : 0);
    if (ready < 0) {
      if (errno == EINTR) continue;
      return posix_fail("poll on {}", name_);
    }
    if (ready == 0) return std::optional<can_frame>{};
    if ((p.revents & (POLLERR | POLLNVAL)) != 0 && (p.revents & POLLIN) == 0) {
      return fail(ErrorCode::kIo, "receive on {}: the descriptor reports an error", name_);
    }
    // Larger than any record we accept, so an oversized one is seen for what it is.
    std::array<std::uint8_t, CANFD_MTU + 8> buf{};
    const ssize_t n = ::recv(fd_.get(), buf.data(), buf.size(), MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return posix_fail("receive on {}", name_);
    }
    if (n == 0) {
      if ((p.revents & POLLHUP) != 0) return fail(ErrorCode::kIo, "receive on {}: the other end is closed", name_);
      return fail(ErrorCode::kInvalidInput, "receive on {}: empty record", name_);
    }
    if (n == static_cast<ssize_t>(CANFD_MTU)) {
      return fail(ErrorCode::kInvalidInput, "receive on {}: a CAN FD frame ({} bytes); only classic frames are handled",
                  name_, n);
    }
    if (n != static_cast<ssize_t>(sizeof(can_frame))) {
      return fail(ErrorCode::kInvalidInput, "receive on {}: a record of {} bytes, not one can_frame ({} bytes)", name_,
                  n, sizeof(can_frame));
    }
    can_frame f{};
    std::memcpy(&f, buf.data(), sizeof f);
    if (f.len > kMaxDataLen) {
      return fail(ErrorCode::kInvalidInput, "receive on {}: frame 0x{:X} with len {} (more than {})", name_, f.can_id,
                  f.len, kMaxDataLen);
    }
    if (!wanted(f)) continue;
    return std::optional<can_frame>{f};
  }
}

}  // namespace detail

std::unique_ptr<FrameStream> adopt_frame_fd(int fd, std::string name, StreamFilters filters) {
  return std::make_unique<detail::FdFrameStream>(detail::UniqueFd(fd), std::move(name), std::move(filters));
}

Result<FramePipe> make_frame_pipe(StreamFilters host_filters) {
  int sv[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0) {
    return detail::posix_fail("socketpair(AF_UNIX, SOCK_SEQPACKET) for a frame pipe");
  }
  FramePipe pipe;
  pipe.host = adopt_frame_fd(sv[0], "pipe:host", std::move(host_filters));
  pipe.node = adopt_frame_fd(sv[1], "pipe:node", StreamFilters{receive_all_filter(), CAN_ERR_MASK});
  return pipe;
}

}  // namespace cadre::can
