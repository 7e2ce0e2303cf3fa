// The cadre-sim camera wire format: what `<run-dir>/<robot>.camera` (a Unix SOCK_STREAM socket)
// carries, frame after frame, from the simulator to the bridge. Pure functions over bytes.
//
//   offset  size  field
//   0       4     magic "CSF1" (0x43 0x53 0x46 0x31)
//   4       4     width, pixels           (u32 little-endian)
//   8       4     height, pixels          (u32 LE)
//   12      4     sequence, per connection from 0; a gap means the simulator dropped frames
//   16      4     length of the payload   (u32 LE, 1 .. kMaxFramePayload)
//   20      len   the frame, JPEG-encoded (cv::imencode ".jpg"), 8-bit BGR once decoded
//
// The simulator never blocks on a slow reader: while the previous frame is still queued it drops
// the new one (the sequence jumps). Thread-safety: plain functions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "cadre/common/error.hpp"

namespace cadre::sim_client {

inline constexpr std::array<std::uint8_t, 4> kFrameMagic{'C', 'S', 'F', '1'};
inline constexpr std::size_t kFrameHeaderSize = 20;
inline constexpr std::uint32_t kMaxFramePayload = std::uint32_t{8} << 20;   // 8 MiB
inline constexpr std::uint32_t kMaxFrameSide = 8192;

struct FrameHeader {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t sequence = 0;
  std::uint32_t length = 0;
  bool operator==(const FrameHeader&) const = default;
};

[[nodiscard]] std::array<std::uint8_t, kFrameHeaderSize> encode_frame_header(const FrameHeader& h);
// `bytes` holds at least kFrameHeaderSize bytes (kInvalidInput otherwise). kInvalidInput for a
// wrong magic, a zero or oversized side, a zero length; kTooLarge above kMaxFramePayload.
[[nodiscard]] Result<FrameHeader> decode_frame_header(std::span<const std::uint8_t> bytes);

}  // namespace cadre::sim_client
