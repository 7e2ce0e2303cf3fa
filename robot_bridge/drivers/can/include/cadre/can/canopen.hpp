// CANopen-lite: the parts of the CiA 301 predefined connection set the payload nodes use
// (NMT, heartbeat, EMCY, PDO1). COB-ID = function code + node id, 11-bit identifiers.
//
//   can_frame f = encode_nmt(NmtCommand::kStart, kAllNodes);       // 000#0100
//   can_frame h = encode_heartbeat(NodeId{0x10}, NmtState::kOperational);   // 710#05
//   auto who = split_cob_id(h.can_id);  // {FunctionCode::kHeartbeat, NodeId{0x10}}
//   auto s = decode_heartbeat(payload(h));   // NmtState::kOperational (toggle bit 7 masked)
//
// Pure functions over bytes; decoders check the length exactly and return kInvalidInput
// otherwise. Thread-safe.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "cadre/common/error.hpp"

namespace cadre::can {

// A CANopen node id, 1..127 (0 addresses every node in an NMT command only).
struct NodeId {
  std::uint8_t value = 0;
  auto operator<=>(const NodeId&) const = default;
};
inline constexpr NodeId kAllNodes{0};
[[nodiscard]] inline bool is_valid_node(NodeId id) { return id.value >= 1 && id.value <= 127; }

enum class FunctionCode : std::uint16_t {
  kNmt = 0x000,
  kEmcy = 0x080,  // 0x080 alone is SYNC
  kTpdo1 = 0x180,
  kRpdo1 = 0x200,
  kHeartbeat = 0x700,
};

// Precondition: is_valid_node(node) (asserted).
[[nodiscard]] canid_t cob_id(FunctionCode fc, NodeId node);

struct CobId {
  FunctionCode function;
  NodeId node;
};
// The function and node of a standard-frame id; nullopt for ids outside the objects above
// (SYNC, TPDO2.., SDO, EFF, RTR and error frames), which payload nodes do not use.
[[nodiscard]] std::optional<CobId> split_cob_id(canid_t can_id);

enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
// The states a heartbeat reports.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
[[nodiscard]] std::string_view to_string(NmtState state);
[[nodiscard]] std::string_view to_string(NmtCommand command);

struct NmtMessage {
  NmtCommand command;
  NodeId target;  // kAllNodes = every node
};
[[nodiscard]] can_frame encode_nmt(NmtCommand command, NodeId target);
[[nodiscard]] Result<NmtMessage> decode_nmt(std::span<const std::uint8_t> data);

[[nodiscard]] can_frame encode_heartbeat(NodeId node, NmtState state);
// One byte; bit 7 (the node-guarding toggle) is masked (christiansandberg/canopen #150).
[[nodiscard]] Result<NmtState> decode_heartbeat(std::span<const std::uint8_t> data);

// EMCY: error code u16 LE, error register u8, 5 vendor bytes (8 bytes). Code 0 = error reset.
struct Emergency {
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::uint8_t vendor[5] = {};
};
inline constexpr std::uint16_t kEmcyErrorReset = 0x0000;
inline constexpr std::uint16_t kEmcyGeneric = 0x1000;
inline constexpr std::uint16_t kEmcyCurrent = 0x2300;     // gripper over-current / stall
inline constexpr std::uint16_t kEmcySensor = 0x5000;      // device hardware (the trace sensor)
[[nodiscard]] can_frame encode_emcy(NodeId node, const Emergency& emcy);
[[nodiscard]] Result<Emergency> decode_emcy(std::span<const std::uint8_t> data);

}  // namespace cadre::can
