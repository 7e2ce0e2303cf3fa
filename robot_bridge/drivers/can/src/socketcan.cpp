// The real SocketCAN CAN_RAW socket (kernel Documentation/networking/can.rst). Only opening
// differs from the pipe; frame I/O is FdFrameStream's.
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <algorithm>
#include <cstring>

#include "cadre/can/frame_stream.hpp"
#include "fd_frame_stream.hpp"
#include "posix.hpp"

namespace cadre::can {

namespace {

Result<void> check_name(const std::string& name) {
  if (name.empty()) return fail(ErrorCode::kInvalidInput, "CAN interface name is empty (expected e.g. can0)");
  if (name.size() >= IFNAMSIZ) {
    return fail(ErrorCode::kInvalidInput, "CAN interface name '{}' is longer than {} characters", name, IFNAMSIZ - 1);
  }
  const bool bad = std::any_of(name.begin(), name.end(), [](char c) {
    return c == '/' || c == ':' || c <= ' ' || static_cast<unsigned char>(c) >= 0x7F;
  });
  if (bad) return fail(ErrorCode::kInvalidInput, "CAN interface name '{}' has a character not allowed in one", name);
  return {};
}

std::unexpected<Error> socket_failure(const std::string& name) {
  const int err = errno;
  switch (err) {
    case EAFNOSUPPORT:
      return fail(ErrorCode::kIo,
                  "cannot open a CAN_RAW socket for '{}': this kernel has no SocketCAN (AF_CAN) support "
                  "(socket(PF_CAN, SOCK_RAW, CAN_RAW) failed with {}); load it with 'modprobe can_raw' or use "
                  "a kernel built with CONFIG_CAN; without CAN hardware use make_frame_pipe()",
                  name, detail::errno_text(err));
    case EPROTONOSUPPORT:
      return fail(ErrorCode::kIo,
                  "cannot open a CAN_RAW socket for '{}': the kernel has AF_CAN but no CAN_RAW protocol ({}); "
                  "load it with 'modprobe can_raw'",
                  name, detail::errno_text(err));
    case EACCES:
    case EPERM:
      return fail(ErrorCode::kIo, "cannot open a CAN_RAW socket for '{}': not permitted ({})", name,
                  detail::errno_text(err));
    default:
      return fail(ErrorCode::kIo, "cannot open a CAN_RAW socket for '{}' ({})", name, detail::errno_text(err));
  }
}

}  // namespace

Result<std::unique_ptr<FrameStream>> open_can_raw(const CanRawOptions& options) {
  if (auto ok = check_name(options.interface); !ok) return std::unexpected(ok.error());
  if (options.filters.size() > CAN_RAW_FILTER_MAX) {
    return fail(ErrorCode::kTooLarge, "{} CAN_RAW filters for '{}'; the kernel takes at most {}", options.filters.size(),
                options.interface, CAN_RAW_FILTER_MAX);
  }

  detail::UniqueFd fd(::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW));
  if (fd.get() < 0) return socket_failure(options.interface);

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, options.interface.data(), options.interface.size());  // length checked above
  if (::ioctl(fd.get(), SIOCGIFINDEX, &ifr) != 0) {
    if (errno == ENODEV) {
      return fail(ErrorCode::kIo,
                  "no network interface named '{}' (ENODEV); bring up the CAN adapter, or for a virtual bus: "
                  "'ip link add dev {} type vcan && ip link set up {}'",
                  options.interface, options.interface, options.interface);
    }
    return detail::posix_fail("ioctl(SIOCGIFINDEX) for CAN interface '{}'", options.interface);
  }

  const auto filter_bytes = static_cast<socklen_t>(options.filters.size() * sizeof(can_filter));
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, options.filters.empty() ? nullptr : options.filters.data(),
                   filter_bytes) != 0) {
    return detail::posix_fail("setsockopt(CAN_RAW_FILTER) on '{}'", options.interface);
  }
  const can_err_mask_t err_mask = options.error_mask;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    return detail::posix_fail("setsockopt(CAN_RAW_ERR_FILTER) on '{}'", options.interface);
  }
  const int own = options.receive_own ? 1 : 0;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) != 0) {
    return detail::posix_fail("setsockopt(CAN_RAW_RECV_OWN_MSGS) on '{}'", options.interface);
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    return detail::posix_fail("bind to CAN interface '{}' (index {})", options.interface, ifr.ifr_ifindex);
  }
  std::unique_ptr<FrameStream> stream =
      std::make_unique<detail::FdFrameStream>(std::move(fd), options.interface, std::nullopt);
  return stream;
}

}  // namespace cadre::can
