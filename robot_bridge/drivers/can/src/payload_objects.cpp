#include "cadre/can/payload_objects.hpp"

namespace cadre::can {

namespace {

void put_u16(std::uint8_t* out, std::uint16_t v) {
  out[0] = static_cast<std::uint8_t>(v & 0xFF);
  out[1] = static_cast<std::uint8_t>(v >> 8);
}
std::uint16_t get_u16(std::span<const std::uint8_t> d, std::size_t at) {
  return static_cast<std::uint16_t>(d[at] | (d[at + 1] << 8));
}

Result<void> check_len(std::string_view what, std::span<const std::uint8_t> data, std::size_t want) {
  if (data.size() != want) return fail(ErrorCode::kInvalidInput, "{}: {} bytes, expected {}", what, data.size(), want);
  return {};
}

}  // namespace

std::array<std::uint8_t, kTraceCommandLen> encode(const TraceCommand& c) {
  std::array<std::uint8_t, kTraceCommandLen> out{};
  out[0] = static_cast<std::uint8_t>(c.kind);
  out[1] = c.sequence;
  put_u16(&out[2], static_cast<std::uint16_t>(c.x_dm));
  put_u16(&out[4], static_cast<std::uint16_t>(c.y_dm));
  return out;
}

Result<TraceCommand> decode_trace_command(std::span<const std::uint8_t> data) {
  if (auto ok = check_len("trace command (RPDO1)", data, kTraceCommandLen); !ok) return std::unexpected(ok.error());
  if (data[0] > static_cast<std::uint8_t>(TraceCommandKind::kSelfTest)) {
    return fail(ErrorCode::kInvalidInput, "trace command (RPDO1): unknown command {}", data[0]);
  }
  TraceCommand c;
  c.kind = static_cast<TraceCommandKind>(data[0]);
  c.sequence = data[1];
  c.x_dm = static_cast<std::int16_t>(get_u16(data, 2));
  c.y_dm = static_cast<std::int16_t>(get_u16(data, 4));
  return c;
}

std::string_view to_string(TraceAlarm alarm) {
  switch (alarm) {
    case TraceAlarm::kNone: return "none";
    case TraceAlarm::kTrace: return "trace";
    case TraceAlarm::kAlarm: return "alarm";
  }
  return "unknown";
}

std::array<std::uint8_t, kTraceReadingLen> encode(const TraceReading& r) {
  CADRE_EXPECTS(r.confidence_pct <= 100);
  CADRE_EXPECTS((r.status & ~kTraceKnownStatus) == 0);
  std::array<std::uint8_t, kTraceReadingLen> out{};
  put_u16(&out[0], r.concentration_ppb);
  out[2] = r.confidence_pct;
  out[3] = static_cast<std::uint8_t>(r.alarm);
  out[4] = r.status;
  out[5] = r.sequence;
  out[6] = r.sample_count;
  out[7] = static_cast<std::uint8_t>(r.temperature_c);
  return out;
}

Result<TraceReading> decode_trace_reading(std::span<const std::uint8_t> data) {
  if (auto ok = check_len("trace reading (TPDO1)", data, kTraceReadingLen); !ok) return std::unexpected(ok.error());
  TraceReading r;
  r.concentration_ppb = get_u16(data, 0);
  if (data[2] > 100) return fail(ErrorCode::kInvalidInput, "trace reading (TPDO1): confidence {} % above 100", data[2]);
  r.confidence_pct = data[2];
  if (data[3] > static_cast<std::uint8_t>(TraceAlarm::kAlarm)) {
    return fail(ErrorCode::kInvalidInput, "trace reading (TPDO1): unknown alarm level {}", data[3]);
  }
  r.alarm = static_cast<TraceAlarm>(data[3]);
  if ((data[4] & ~kTraceKnownStatus) != 0) {
    return fail(ErrorCode::kInvalidInput, "trace reading (TPDO1): unknown status bits 0x{:02X}", data[4]);
  }
  r.status = data[4];
  r.sequence = data[5];
  r.sample_count = data[6];
  r.temperature_c = static_cast<std::int8_t>(data[7]);
  return r;
}

std::string_view to_string(GripperCommandKind kind) {
  switch (kind) {
    case GripperCommandKind::kStop: return "stop";
    case GripperCommandKind::kOpen: return "open";
    case GripperCommandKind::kClose: return "close";
    case GripperCommandKind::kHold: return "hold";
  }
  return "unknown";
}

std::array<std::uint8_t, kGripperCommandLen> encode(const GripperCommand& c) {
  CADRE_EXPECTS(c.force_pct <= 100);
  return {static_cast<std::uint8_t>(c.kind), c.force_pct, c.sequence};
}

Result<GripperCommand> decode_gripper_command(std::span<const std::uint8_t> data) {
  if (auto ok = check_len("gripper command (RPDO1)", data, kGripperCommandLen); !ok) return std::unexpected(ok.error());
  if (data[0] > static_cast<std::uint8_t>(GripperCommandKind::kHold)) {
    return fail(ErrorCode::kInvalidInput, "gripper command (RPDO1): unknown command {}", data[0]);
  }
  if (data[1] > 100) return fail(ErrorCode::kInvalidInput, "gripper command (RPDO1): force {} % above 100", data[1]);
  return GripperCommand{static_cast<GripperCommandKind>(data[0]), data[1], data[2]};
}

std::string_view to_string(GripperState state) {
  switch (state) {
    case GripperState::kIdle: return "idle";
    case GripperState::kOpening: return "opening";
    case GripperState::kOpen: return "open";
    case GripperState::kClosing: return "closing";
    case GripperState::kClosed: return "closed";
    case GripperState::kHolding: return "holding";
    case GripperState::kFault: return "fault";
  }
  return "unknown";
}

std::array<std::uint8_t, kGripperStatusLen> encode(const GripperStatus& s) {
  CADRE_EXPECTS(s.position_pct <= 100);
  CADRE_EXPECTS((s.faults & ~kGripperKnownFaults) == 0);
  std::array<std::uint8_t, kGripperStatusLen> out{};
  out[0] = static_cast<std::uint8_t>(s.state);
  out[1] = s.position_pct;
  put_u16(&out[2], s.force_dn);
  out[4] = s.sequence;
  out[5] = s.faults;
  return out;
}

Result<GripperStatus> decode_gripper_status(std::span<const std::uint8_t> data) {
  if (auto ok = check_len("gripper status (TPDO1)", data, kGripperStatusLen); !ok) return std::unexpected(ok.error());
  if (data[0] > static_cast<std::uint8_t>(GripperState::kFault)) {
    return fail(ErrorCode::kInvalidInput, "gripper status (TPDO1): unknown state {}", data[0]);
  }
  if (data[1] > 100) return fail(ErrorCode::kInvalidInput, "gripper status (TPDO1): position {} % above 100", data[1]);
  if ((data[5] & ~kGripperKnownFaults) != 0) {
    return fail(ErrorCode::kInvalidInput, "gripper status (TPDO1): unknown fault bits 0x{:02X}", data[5]);
  }
  GripperStatus s;
  s.state = static_cast<GripperState>(data[0]);
  s.position_pct = data[1];
  s.force_dn = get_u16(data, 2);
  s.sequence = data[4];
  s.faults = data[5];
  return s;
}

}  // namespace cadre::can
