// FrameStream: the seam between CAN logic and the operating system. One send() or receive() is
// one `struct can_frame`; everything above (PayloadBus, the emulators) sees only this interface.
//
//   auto bus = open_can_raw({.interface = "can0", .error_mask = CAN_ERR_MASK});
//   if (!bus) { fmt::print(stderr, "{}\n", bus.error().message); return 2; }   // e.g. no AF_CAN
//   (*bus)->send(make_frame(0x000, {0x01, 0x00}));
//   auto got = (*bus)->receive(std::chrono::milliseconds{0});   // poll; nullopt on timeout
//
//   auto pipe = make_frame_pipe();   // tests, the simulator: two connected ends, no kernel CAN
//   pipe->host->send(f);  pipe->node->receive(0ms) == f
//
// Two implementations share one frame I/O path (poll/read/write of 16-byte records on an fd):
// - open_can_raw(): a CAN_RAW socket bound to an interface (if_nametoindex / SIOCGIFINDEX), with
//   CAN_RAW_FILTER and CAN_RAW_ERR_FILTER. Where the kernel has no AF_CAN (this development
//   machine, many CI runners) it fails with an Error that says so; it never aborts.
// - make_frame_pipe(): a socketpair(AF_UNIX, SOCK_SEQPACKET), which keeps record boundaries, so a
//   can_frame crosses intact. The kernel's receive filters and error-frame mask are applied in
//   user space on that path with the same rule (frame.hpp), so both behave alike.
//
// Received error frames (CAN_ERR_FLAG) are returned as frames, like the kernel does; decode them
// with decode_error_frame(). A record that is not exactly one can_frame (a CAN FD frame, a short
// write on the pipe) is an Error (kInvalidInput) and is consumed; the stream stays usable.
//
// Thread-safety: one thread per stream object (send and receive may not race on one object).
#pragma once

#include <linux/can.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"

namespace cadre::can {

class FrameStream {
 public:
  virtual ~FrameStream() = default;
  FrameStream() = default;
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  // Writes one frame; kIo with the errno name when the OS refuses (ENOBUFS on a busy bus, EPIPE
  // when the peer is gone). Does not block: a full queue is an error, not a wait.
  [[nodiscard]] virtual Result<void> send(const can_frame& frame) = 0;
  // Waits up to `timeout` (0 = poll) for one frame that passes the filters. nullopt on timeout.
  [[nodiscard]] virtual Result<std::optional<can_frame>> receive(std::chrono::milliseconds timeout) = 0;
  // A readable name for messages ("can0", "pipe:host").
  [[nodiscard]] virtual const std::string& name() const = 0;
};

// Receive filters and error mask, with the kernel's defaults at bind: receive everything, no
// error frames.
struct StreamFilters {
  std::vector<can_filter> filters = {{0, 0}};
  can_err_mask_t error_mask = 0;
};

struct CanRawOptions {
  std::string interface;                  // "can0"; at most IFNAMSIZ-1 characters
  std::vector<can_filter> filters = {{0, 0}};  // CAN_RAW_FILTER; empty = send-only
  can_err_mask_t error_mask = 0;          // CAN_RAW_ERR_FILTER; CAN_ERR_MASK = every class
  bool receive_own = false;               // CAN_RAW_RECV_OWN_MSGS
};

// A real SocketCAN CAN_RAW socket. Errors (all kIo unless noted) name the interface and the
// cause: no AF_CAN in the kernel (EAFNOSUPPORT), no can_raw protocol (EPROTONOSUPPORT), no such
// interface (ENODEV, with how to create one), a bad name (kInvalidInput), too many filters
// (kTooLarge), and any other failed call with its errno name.
[[nodiscard]] Result<std::unique_ptr<FrameStream>> open_can_raw(const CanRawOptions& options);

// Two connected ends of a SOCK_SEQPACKET socketpair: what one sends the other receives.
struct FramePipe {
  std::unique_ptr<FrameStream> host;
  std::unique_ptr<FrameStream> node;
};
// `host_filters` applies to frames the host end receives (the emulated CAN_RAW_FILTER).
[[nodiscard]] Result<FramePipe> make_frame_pipe(StreamFilters host_filters = {});

// Wraps an already-open, record-preserving fd (takes ownership; closed on destruction).
// Exposed for tests that inject malformed records through the raw fd of a socketpair.
[[nodiscard]] std::unique_ptr<FrameStream> adopt_frame_fd(int fd, std::string name, StreamFilters filters = {});

}  // namespace cadre::can
