#include "cadre/can/canopen.hpp"

#include "cadre/can/frame.hpp"

namespace cadre::can {

canid_t cob_id(FunctionCode fc, NodeId node) {
  CADRE_EXPECTS(is_valid_node(node));
  return static_cast<canid_t>(fc) + node.value;
}

std::optional<CobId> split_cob_id(canid_t can_id) {
  if ((can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0 || can_id > CAN_SFF_MASK) return std::nullopt;
  if (can_id == 0) return CobId{FunctionCode::kNmt, kAllNodes};
  const auto node = NodeId{static_cast<std::uint8_t>(can_id & 0x7F)};
  if (!is_valid_node(node)) return std::nullopt;  // 0x080 (SYNC), 0x180 ... with node 0
  switch (can_id & 0x780) {
    case 0x080: return CobId{FunctionCode::kEmcy, node};
    case 0x180: return CobId{FunctionCode::kTpdo1, node};
    case 0x200: return CobId{FunctionCode::kRpdo1, node};
    case 0x700: return CobId{FunctionCode::kHeartbeat, node};
    default: return std::nullopt;
  }
}

std::string_view to_string(NmtState state) {
  switch (state) {
    case NmtState::kBootUp: return "boot-up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre-operational";
  }
  return "unknown";
}

std::string_view to_string(NmtCommand command) {
  switch (command) {
    case NmtCommand::kStart: return "start";
    case NmtCommand::kStop: return "stop";
    case NmtCommand::kEnterPreOperational: return "enter pre-operational";
    case NmtCommand::kResetNode: return "reset node";
    case NmtCommand::kResetCommunication: return "reset communication";
  }
  return "unknown";
}

can_frame encode_nmt(NmtCommand command, NodeId target) {
  CADRE_EXPECTS(target == kAllNodes || is_valid_node(target));
  return make_frame(0x000, {static_cast<std::uint8_t>(command), target.value});
}

Result<NmtMessage> decode_nmt(std::span<const std::uint8_t> data) {
  if (data.size() != 2) return fail(ErrorCode::kInvalidInput, "NMT command: {} bytes, expected 2", data.size());
  NmtCommand command{};
  switch (data[0]) {
    case 0x01: command = NmtCommand::kStart; break;
    case 0x02: command = NmtCommand::kStop; break;
    case 0x80: command = NmtCommand::kEnterPreOperational; break;
    case 0x81: command = NmtCommand::kResetNode; break;
    case 0x82: command = NmtCommand::kResetCommunication; break;
    default: return fail(ErrorCode::kInvalidInput, "NMT command: unknown command specifier 0x{:02X}", data[0]);
  }
  const NodeId target{data[1]};
  if (target != kAllNodes && !is_valid_node(target)) {
    return fail(ErrorCode::kInvalidInput, "NMT command: node id {} outside 0..127", data[1]);
  }
  return NmtMessage{command, target};
}

can_frame encode_heartbeat(NodeId node, NmtState state) {
  return make_frame(cob_id(FunctionCode::kHeartbeat, node), {static_cast<std::uint8_t>(state)});
}

Result<NmtState> decode_heartbeat(std::span<const std::uint8_t> data) {
  if (data.size() != 1) return fail(ErrorCode::kInvalidInput, "heartbeat: {} bytes, expected 1", data.size());
  switch (data[0] & 0x7F) {
    case 0x00: return NmtState::kBootUp;
    case 0x04: return NmtState::kStopped;
    case 0x05: return NmtState::kOperational;
    case 0x7F: return NmtState::kPreOperational;
    default: return fail(ErrorCode::kInvalidInput, "heartbeat: unknown NMT state 0x{:02X}", data[0] & 0x7F);
  }
}

can_frame encode_emcy(NodeId node, const Emergency& emcy) {
  return make_frame(cob_id(FunctionCode::kEmcy, node),
                    {static_cast<std::uint8_t>(emcy.error_code & 0xFF), static_cast<std::uint8_t>(emcy.error_code >> 8),
                     emcy.error_register, emcy.vendor[0], emcy.vendor[1], emcy.vendor[2], emcy.vendor[3],
                     emcy.vendor[4]});
}

Result<Emergency> decode_emcy(std::span<const std::uint8_t> data) {
  if (data.size() != 8) return fail(ErrorCode::kInvalidInput, "EMCY: {} bytes, expected 8", data.size());
  Emergency e;
  e.error_code = static_cast<std::uint16_t>(data[0] | (data[1] << 8));
  e.error_register = data[2];
  for (std::size_t i = 0; i < 5; ++i) e.vendor[i] = data[3 + i];
  return e;
}

}  // namespace cadre::can
