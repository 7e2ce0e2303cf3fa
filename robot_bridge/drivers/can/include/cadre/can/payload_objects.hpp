// Process data of the two payload nodes (cadre's own application mapping, all little-endian;
// the table is in robot_bridge/drivers/can/README.md):
//
//   explosive-trace detector (default node 0x10)
//     RPDO1 0x210, 8 bytes: command u8, sequence u8, x i16 dm, y i16 dm, reserved u16
//     TPDO1 0x190, 8 bytes: concentration u16 ppb, confidence u8 %, alarm u8, status u8,
//                           echoed sequence u8, sample counter u8, temperature i8 degC
//   gripper controller (default node 0x11)
//     RPDO1 0x211, 3 bytes: command u8, force limit u8 %, sequence u8
//     TPDO1 0x191, 6 bytes: state u8, position u8 % open, force u16 (0.1 N), echoed sequence u8,
//                           fault bits u8
//
//   auto bytes = encode(TraceCommand{.kind = TraceCommandKind::kSampleAt, .sequence = 7,
//                                    .x_dm = 125, .y_dm = -40});
//   Result<TraceReading> r = decode_trace_reading(payload(frame));   // from TPDO1
//
// Decoders are total over any byte span: exact length, known enum values and ranges, else
// kInvalidInput naming the field. Encoders take values their decoders accept (asserted).
// Thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "cadre/common/error.hpp"

namespace cadre::can {

// --- explosive-trace detector --------------------------------------------------------------

enum class TraceCommandKind : std::uint8_t {
  kIdle = 0,      // stop sampling (no reply)
  kSample = 1,    // sample where the robot is
  kSampleAt = 2,  // sample at (x, y), world frame, decimetres
  kSelfTest = 3,  // a reading with the self-test result in status (kTraceSelfTestOk)
};
struct TraceCommand {
  TraceCommandKind kind = TraceCommandKind::kSample;
  std::uint8_t sequence = 0;
  std::int16_t x_dm = 0;  // only for kSampleAt
  std::int16_t y_dm = 0;
};
inline constexpr std::size_t kTraceCommandLen = 8;
[[nodiscard]] std::array<std::uint8_t, kTraceCommandLen> encode(const TraceCommand& c);
[[nodiscard]] Result<TraceCommand> decode_trace_command(std::span<const std::uint8_t> data);

enum class TraceAlarm : std::uint8_t { kNone = 0, kTrace = 1, kAlarm = 2 };
[[nodiscard]] std::string_view to_string(TraceAlarm alarm);
// status bits
inline constexpr std::uint8_t kTraceWarmingUp = 0x01;
inline constexpr std::uint8_t kTraceFault = 0x02;
inline constexpr std::uint8_t kTraceSaturated = 0x04;
inline constexpr std::uint8_t kTraceSelfTestOk = 0x08;
inline constexpr std::uint8_t kTraceKnownStatus = 0x0F;

struct TraceReading {
  std::uint16_t concentration_ppb = 0;
  std::uint8_t confidence_pct = 0;  // 0..100
  TraceAlarm alarm = TraceAlarm::kNone;
  std::uint8_t status = 0;          // kTrace* bits
  std::uint8_t sequence = 0;        // of the command answered
  std::uint8_t sample_count = 0;    // wraps at 256
  std::int8_t temperature_c = 0;
  [[nodiscard]] bool fault() const { return (status & kTraceFault) != 0; }
  bool operator==(const TraceReading&) const = default;
};
inline constexpr std::size_t kTraceReadingLen = 8;
[[nodiscard]] std::array<std::uint8_t, kTraceReadingLen> encode(const TraceReading& r);
[[nodiscard]] Result<TraceReading> decode_trace_reading(std::span<const std::uint8_t> data);

// --- gripper controller ----------------------------------------------------------------------

enum class GripperCommandKind : std::uint8_t {
  kStop = 0,   // stop moving, release force
  kOpen = 1,   // move to fully open
  kClose = 2,  // close until closed or until an object is held at the force limit
  kHold = 3,   // stay where it is and clamp at the force limit
};
[[nodiscard]] std::string_view to_string(GripperCommandKind kind);
struct GripperCommand {
  GripperCommandKind kind = GripperCommandKind::kStop;
  std::uint8_t force_pct = 50;  // 0..100 of the rated force
  std::uint8_t sequence = 0;
};
inline constexpr std::size_t kGripperCommandLen = 3;
[[nodiscard]] std::array<std::uint8_t, kGripperCommandLen> encode(const GripperCommand& c);
[[nodiscard]] Result<GripperCommand> decode_gripper_command(std::span<const std::uint8_t> data);

enum class GripperState : std::uint8_t {
  kIdle = 0,
  kOpening = 1,
  kOpen = 2,
  kClosing = 3,
  kClosed = 4,
  kHolding = 5,
  kFault = 6,
};
[[nodiscard]] std::string_view to_string(GripperState state);
// fault bits
inline constexpr std::uint8_t kGripperOverCurrent = 0x01;
inline constexpr std::uint8_t kGripperStall = 0x02;
inline constexpr std::uint8_t kGripperOverTemperature = 0x04;
inline constexpr std::uint8_t kGripperKnownFaults = 0x07;

struct GripperStatus {
  GripperState state = GripperState::kIdle;
  std::uint8_t position_pct = 0;  // 0 closed .. 100 open
  std::uint16_t force_dn = 0;     // decinewtons (0.1 N)
  std::uint8_t sequence = 0;      // of the last command accepted
  std::uint8_t faults = 0;        // kGripper* bits
  [[nodiscard]] bool fault() const { return state == GripperState::kFault || faults != 0; }
  bool operator==(const GripperStatus&) const = default;
};
inline constexpr std::size_t kGripperStatusLen = 6;
[[nodiscard]] std::array<std::uint8_t, kGripperStatusLen> encode(const GripperStatus& s);
[[nodiscard]] Result<GripperStatus> decode_gripper_status(std::span<const std::uint8_t> data);

}  // namespace cadre::can
