// Classic CAN frames (`struct can_frame`, linux/can.h) as values: construction, comparison, the
// CAN_RAW receive-filter rule applied in user space, and error frames decoded into words.
//
//   can_frame f = make_frame(0x190, {0x2C, 0x01});        // SFF id 0x190, len 2
//   can_frame e = make_frame(kEffFlag | 0x12345678, {});   // EFF id
//   bool pass = passes_filters({{0x190, kSffExactMask}}, f); // kernel CAN_RAW_FILTER semantics
//   if (is_error_frame(f)) log(decode_error_frame(f).text);
//
// Only classic frames (at most 8 data bytes); CAN FD is out of scope. Pure functions, plain
// values: thread-safe.
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

namespace cadre::can {

inline constexpr canid_t kEffFlag = CAN_EFF_FLAG;
inline constexpr canid_t kRtrFlag = CAN_RTR_FLAG;
inline constexpr canid_t kErrFlag = CAN_ERR_FLAG;
inline constexpr canid_t kSffMask = CAN_SFF_MASK;
inline constexpr canid_t kEffMask = CAN_EFF_MASK;
inline constexpr std::size_t kMaxDataLen = CAN_MAX_DLEN;
// The mask that matches one SFF id exactly (so EFF 0xXXXXX123 and RTR frames do not pass).
inline constexpr canid_t kSffExactMask = CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK;

// A frame with `id` (flags included) and `data` (at most 8 bytes: precondition, asserted).
[[nodiscard]] can_frame make_frame(canid_t id, std::span<const std::uint8_t> data);
[[nodiscard]] can_frame make_frame(canid_t id, std::initializer_list<std::uint8_t> data);
// An RTR frame that requests `len` bytes (0..8).
[[nodiscard]] can_frame make_remote_frame(canid_t id, std::uint8_t len = 0);

// The data bytes in use (len clamped to 8, so a hostile len never reads past data[]).
[[nodiscard]] std::span<const std::uint8_t> payload(const can_frame& f);

[[nodiscard]] inline bool is_extended(const can_frame& f) { return (f.can_id & CAN_EFF_FLAG) != 0; }
[[nodiscard]] inline bool is_remote(const can_frame& f) { return (f.can_id & CAN_RTR_FLAG) != 0; }
[[nodiscard]] inline bool is_error_frame(const can_frame& f) { return (f.can_id & CAN_ERR_FLAG) != 0; }
// The identifier without flags: 11 bits for SFF, 29 for EFF.
[[nodiscard]] inline canid_t identifier(const can_frame& f) {
  return f.can_id & (is_extended(f) ? CAN_EFF_MASK : CAN_SFF_MASK);
}

// Same id, len, len8_dlc and used data bytes (padding and unused data bytes are ignored).
[[nodiscard]] bool same_frame(const can_frame& a, const can_frame& b);

// The kernel's CAN_RAW_FILTER rule: a frame passes when any filter matches
// (`id & mask == filter.can_id & mask`; CAN_INV_FILTER in filter.can_id inverts that filter).
// Error frames are not subject to these filters (see passes_error_mask). An empty filter list
// passes nothing (a send-only socket), as in the kernel.
[[nodiscard]] bool passes_filters(std::span<const can_filter> filters, const can_frame& f);
// The kernel's CAN_RAW_ERR_FILTER rule: an error frame passes when its class bits meet the mask.
[[nodiscard]] bool passes_error_mask(can_err_mask_t mask, const can_frame& f);
// One filter that receives everything: the kernel's default at bind.
[[nodiscard]] std::vector<can_filter> receive_all_filter();

// An error frame decoded (linux/can/error.h): its classes and details, and one readable line,
// e.g. "bus-off; controller: tx-passive; tx errors 128, rx errors 0".
struct BusError {
  canid_t classes = 0;            // CAN_ERR_* class bits from can_id
  std::uint8_t controller = 0;    // data[1]: CAN_ERR_CRTL_* bits
  std::uint8_t protocol = 0;      // data[2]: CAN_ERR_PROT_* type bits
  std::uint8_t tx_errors = 0;     // data[6], meaningful when CAN_ERR_CNT is set
  std::uint8_t rx_errors = 0;     // data[7]
  std::string text;
};
// Precondition: is_error_frame(f). A frame shorter than 8 bytes decodes with missing details 0.
[[nodiscard]] BusError decode_error_frame(const can_frame& f);

}  // namespace cadre::can
