#include "cadre/sim_client/camera_framing.hpp"

#include <algorithm>

namespace cadre::sim_client {
namespace {
void put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
}  // namespace

std::array<std::uint8_t, kFrameHeaderSize> encode_frame_header(const FrameHeader& h) {
  std::array<std::uint8_t, kFrameHeaderSize> out{};
  std::copy(kFrameMagic.begin(), kFrameMagic.end(), out.begin());
  put32(out.data() + 4, h.width);
  put32(out.data() + 8, h.height);
  put32(out.data() + 12, h.sequence);
  put32(out.data() + 16, h.length);
  return out;
}

Result<FrameHeader> decode_frame_header(std::span<const std::uint8_t> b) {
  if (b.size() < kFrameHeaderSize) {
    return fail(ErrorCode::kInvalidInput, "camera frame header: {} bytes, expected {}", b.size(), kFrameHeaderSize);
  }
  if (!std::equal(kFrameMagic.begin(), kFrameMagic.end(), b.begin())) {
    return fail(ErrorCode::kInvalidInput, "camera frame header: bad magic {:02x} {:02x} {:02x} {:02x}, expected 'CSF1'",
                b[0], b[1], b[2], b[3]);
  }
  FrameHeader h{get32(b.data() + 4), get32(b.data() + 8), get32(b.data() + 12), get32(b.data() + 16)};
  if (h.width == 0 || h.height == 0 || h.width > kMaxFrameSide || h.height > kMaxFrameSide) {
    return fail(ErrorCode::kInvalidInput, "camera frame header: size {}x{}, expected 1..{} per side", h.width, h.height,
                kMaxFrameSide);
  }
  if (h.length == 0) return fail(ErrorCode::kInvalidInput, "camera frame header: empty payload");
  if (h.length > kMaxFramePayload) {
    return fail(ErrorCode::kTooLarge, "camera frame header: payload of {} bytes, expected at most {}", h.length,
                kMaxFramePayload);
  }
  return h;
}

}  // namespace cadre::sim_client
