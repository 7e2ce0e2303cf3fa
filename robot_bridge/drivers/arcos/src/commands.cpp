#include "cadre/arcos/commands.hpp"

#include <cstdlib>

namespace cadre::arcos {

namespace {
std::vector<std::uint8_t> must_frame(const std::vector<std::uint8_t>& payload) {
  auto f = encode_frame(payload);
  CADRE_EXPECTS(f.has_value());   // callers bound the payload size
  return std::move(*f);
}
}  // namespace

std::vector<std::uint8_t> encode_command_raw(std::uint8_t cmd) { return must_frame({cmd}); }

std::vector<std::uint8_t> encode_command(Command cmd) { return encode_command_raw(static_cast<std::uint8_t>(cmd)); }

Result<std::vector<std::uint8_t>> encode_command_int(Command cmd, int value) {
  if (value > kMaxIntArg || value < -kMaxIntArg) {
    return fail(ErrorCode::kInvalidInput, "arcos: int argument {} of command {} exceeds +-{}", value,
                static_cast<int>(cmd), kMaxIntArg);
  }
  const auto magnitude = static_cast<std::uint16_t>(std::abs(value));
  std::vector<std::uint8_t> payload{static_cast<std::uint8_t>(cmd),
                                    static_cast<std::uint8_t>(value < 0 ? ArgType::kNegInt : ArgType::kInt)};
  put_u16(payload, magnitude);
  return must_frame(payload);
}

Result<std::vector<std::uint8_t>> encode_command_string(Command cmd, std::string_view s) {
  if (s.size() > kMaxStringArg) {
    return fail(ErrorCode::kTooLarge, "arcos: string argument of {} chars exceeds {}", s.size(), kMaxStringArg);
  }
  std::vector<std::uint8_t> payload{static_cast<std::uint8_t>(cmd), static_cast<std::uint8_t>(ArgType::kString),
                                    static_cast<std::uint8_t>(s.size())};
  put_cstr(payload, s);
  return must_frame(payload);
}

Result<std::vector<std::uint8_t>> encode_vel2(int left, int right) {
  if (left < -128 || left > 127 || right < -128 || right > 127) {
    return fail(ErrorCode::kInvalidInput, "arcos: VEL2 wheel values ({}, {}) outside [-128, 127]", left, right);
  }
  const auto packed = static_cast<std::int16_t>(static_cast<std::uint16_t>(
      (static_cast<std::uint8_t>(static_cast<std::int8_t>(left)) << 8) | static_cast<std::uint8_t>(static_cast<std::int8_t>(right))));
  return encode_command_int(Command::kVel2, packed);
}

Result<ClientCommand> parse_client_command(const Packet& packet) {
  ClientCommand c;
  c.number = packet.type;
  if (packet.data.empty()) return c;
  ByteReader r(packet.data);
  auto type = r.u8("argument type");
  if (!type) return std::unexpected(type.error());
  switch (static_cast<ArgType>(*type)) {
    case ArgType::kInt:
    case ArgType::kNegInt: {
      auto v = r.u16("int argument");
      if (!v) return std::unexpected(v.error());
      c.int_arg = static_cast<ArgType>(*type) == ArgType::kInt ? static_cast<int>(*v) : -static_cast<int>(*v);
      return c;
    }
    case ArgType::kString: {
      auto len = r.u8("string length");
      if (!len) return std::unexpected(len.error());
      if (r.remaining() < *len) {
        return fail(ErrorCode::kInvalidInput, "arcos: string argument of {} chars, {} bytes left", *len, r.remaining());
      }
      const auto begin = packet.data.begin() + static_cast<std::ptrdiff_t>(r.position());
      c.string_arg = std::string(begin, begin + *len);
      return c;
    }
  }
  return fail(ErrorCode::kInvalidInput, "arcos: unknown argument type 0x{:02X} for command {}", *type, packet.type);
}

}  // namespace cadre::arcos
