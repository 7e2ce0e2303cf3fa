// ARCOS client commands (client -> robot): numbers, argument types, encoders, and the parser the
// robot side (the emulator) uses.
//
//   auto frame = encode_command_int(Command::kVel, -200);   // FA FB 06 0B 1B C8 00 D3 1B
//   auto pulse = encode_command(Command::kPulse);            // FA FB 03 00 00 00
//   auto cmd = parse_client_command(packet);                 // {kVel, int_arg = -200}
//
// Facts (notes §1.3, §1.4): argument type 0x3B positive int, 0x1B negative int (magnitude
// follows), 0x2B string (length byte, chars; ARIA's comStr appends a NUL, so do we); integers are
// 2 bytes LSB first; a command with no argument is the bare command byte. VEL2 packs
// (left << 8 | right) as a signed 16-bit value sent through the int encoding.
// Pure functions. Thread-safety: none needed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/arcos/packet.hpp"

namespace cadre::arcos {

enum class Command : std::uint8_t {
  kPulse = 0,   // also SYNC0
  kOpen = 1,    // also SYNC1
  kClose = 2,   // also SYNC2
  kPolling = 3,
  kEnable = 4,
  kSetA = 5,
  kSetV = 6,
  kSetO = 7,
  kMove = 8,
  kRotate = 9,
  kSetRv = 10,
  kVel = 11,
  kHead = 12,
  kDHead = 13,
  kSay = 15,
  kConfig = 18,
  kEncoder = 19,
  kRVel = 21,
  kSetRa = 23,
  kSonar = 28,
  kStop = 29,
  kDigOut = 30,
  kVel2 = 32,
  kGripper = 33,
  kBumpStall = 44,
  kHostBaud = 50,
  kEStop = 55,
};
inline constexpr std::uint8_t kSync0 = 0;
inline constexpr std::uint8_t kSync1 = 1;
inline constexpr std::uint8_t kSync2 = 2;

enum class ArgType : std::uint8_t { kInt = 0x3B, kNegInt = 0x1B, kString = 0x2B };

inline constexpr int kMaxIntArg = 0xFFFF;            // magnitude carried in 2 bytes
inline constexpr std::size_t kMaxStringArg = kMaxPayload - 4;   // cmd, type, length, NUL

// Bare command byte: FA FB 03 cmd 00 cmd.
[[nodiscard]] std::vector<std::uint8_t> encode_command(Command cmd);
[[nodiscard]] std::vector<std::uint8_t> encode_command_raw(std::uint8_t cmd);
// |value| > kMaxIntArg is kInvalidInput.
[[nodiscard]] Result<std::vector<std::uint8_t>> encode_command_int(Command cmd, int value);
// More than kMaxStringArg chars is kTooLarge.
[[nodiscard]] Result<std::vector<std::uint8_t>> encode_command_string(Command cmd, std::string_view s);
// VEL2: left and right wheel speeds in units of the robot's Vel2Divisor, each in [-128, 127].
[[nodiscard]] Result<std::vector<std::uint8_t>> encode_vel2(int left, int right);

// What a robot receives.
struct ClientCommand {
  std::uint8_t number = 0;
  std::optional<int> int_arg;             // signed by the type byte
  std::optional<std::string> string_arg;
  friend bool operator==(const ClientCommand&, const ClientCommand&) = default;
};

// A bare command, or a command with one well-formed argument. An unknown type byte or a
// truncated argument is kInvalidInput.
[[nodiscard]] Result<ClientCommand> parse_client_command(const Packet& packet);

}  // namespace cadre::arcos
