#include "cadre/can/text_format.hpp"

#include <fmt/format.h>

#include "cadre/can/frame.hpp"

namespace cadre::can {

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// A printable form of one input character for messages.
std::string shown(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7F) return fmt::format("'{}'", c);
  return fmt::format("byte 0x{:02X}", u);
}

constexpr char kHexUpper[] = "0123456789ABCDEF";

}  // namespace

Result<can_frame> parse_frame(std::string_view text) {
  if (text.empty()) return fail(ErrorCode::kInvalidInput, "empty CAN frame text (expected e.g. 123#DEADBEEF)");
  const std::size_t hash = text.find('#');
  if (hash == std::string_view::npos) {
    return fail(ErrorCode::kInvalidInput, "'#' missing after the CAN id in \"{}\" (expected e.g. 123#DEADBEEF)",
                text.substr(0, 32));
  }
  const std::string_view id_text = text.substr(0, hash);
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < id_text.size(); ++i) {
    const int v = hex_value(id_text[i]);
    if (v < 0) return fail(ErrorCode::kInvalidInput, "column {}: {} is not a hex digit in the CAN id", i + 1, shown(id_text[i]));
    if (i < 8) value = (value << 4) | static_cast<std::uint32_t>(v);
  }
  can_frame f{};
  if (id_text.size() == 3) {
    if (value > CAN_SFF_MASK) {
      return fail(ErrorCode::kInvalidInput, "CAN id 0x{:03X} out of range: a standard (3-digit) id is at most 0x7FF",
                  value);
    }
    f.can_id = value;
  } else if (id_text.size() == 8) {
    if ((value & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0) {
      return fail(ErrorCode::kInvalidInput,
                  "CAN id 0x{:08X} out of range: an extended id is at most 0x1FFFFFFF (0x2xxxxxxx = error frame)",
                  value);
    }
    f.can_id = (value & CAN_ERR_FLAG) != 0 ? value : (value | CAN_EFF_FLAG);
  } else {
    return fail(ErrorCode::kInvalidInput,
                "CAN id '{}' has {} hex digits; expected 3 (standard id) or 8 (extended id or error frame)",
                id_text.substr(0, 16), id_text.size());
  }

  std::size_t i = hash + 1;
  auto col = [](std::size_t index) { return index + 1; };
  if (i < text.size() && text[i] == '#') {
    return fail(ErrorCode::kInvalidInput, "column {}: CAN FD frames (\"##\") are not supported, only classic CAN",
                col(i));
  }
  if (i < text.size() && (text[i] == 'R' || text[i] == 'r')) {
    if (is_error_frame(f)) return fail(ErrorCode::kInvalidInput, "column {}: an error frame cannot be a remote frame", col(i));
    f.can_id |= CAN_RTR_FLAG;
    ++i;
    if (i < text.size() && text[i] != '_') {
      const int v = hex_value(text[i]);
      if (v < 0 || v > static_cast<int>(kMaxDataLen)) {
        return fail(ErrorCode::kInvalidInput, "column {}: {} is not a remote-frame length 0..8", col(i), shown(text[i]));
      }
      f.len = static_cast<std::uint8_t>(v);
      ++i;
    }
  } else {
    std::size_t count = 0;
    while (i < text.size() && text[i] != '_') {
      if (text[i] == '.') {
        if (count == 0 || i + 1 >= text.size() || text[i + 1] == '.' || text[i + 1] == '_') {
          return fail(ErrorCode::kInvalidInput, "column {}: '.' may only separate two data bytes", col(i));
        }
        ++i;
        continue;
      }
      const int hi = hex_value(text[i]);
      if (hi < 0) return fail(ErrorCode::kInvalidInput, "column {}: {} is not a hex digit in the data", col(i), shown(text[i]));
      if (i + 1 >= text.size() || text[i + 1] == '.' || text[i + 1] == '_') {
        return fail(ErrorCode::kInvalidInput, "column {}: odd number of hex digits in the data (a byte needs two)",
                    col(i));
      }
      const int lo = hex_value(text[i + 1]);
      if (lo < 0) {
        return fail(ErrorCode::kInvalidInput, "column {}: {} is not a hex digit in the data", col(i + 1),
                    shown(text[i + 1]));
      }
      if (count == kMaxDataLen) {
        return fail(ErrorCode::kTooLarge, "column {}: payload too long: more than {} data bytes (classic CAN)", col(i),
                    kMaxDataLen);
      }
      f.data[count++] = static_cast<std::uint8_t>((hi << 4) | lo);
      i += 2;
    }
    f.len = static_cast<std::uint8_t>(count);
  }
  if (i < text.size()) {
    // Only `_<dlc>` may follow: len8_dlc 9..F of an 8-byte frame.
    if (text[i] != '_' || f.len != kMaxDataLen) {
      return fail(ErrorCode::kInvalidInput, "column {}: unexpected {} after the frame", col(i), shown(text[i]));
    }
    const int v = i + 1 < text.size() ? hex_value(text[i + 1]) : -1;
    if (v < 9 || i + 2 != text.size()) {
      return fail(ErrorCode::kInvalidInput, "column {}: '_' must be followed by one DLC digit 9..F and the end", col(i));
    }
    f.len8_dlc = static_cast<std::uint8_t>(v);
  }
  return f;
}

std::string format_frame(const can_frame& f) {
  std::string out;
  if (is_error_frame(f)) {
    out = fmt::format("{:08X}", f.can_id & (CAN_ERR_MASK | CAN_ERR_FLAG));
  } else if (is_extended(f)) {
    out = fmt::format("{:08X}", f.can_id & CAN_EFF_MASK);
  } else {
    out = fmt::format("{:03X}", f.can_id & CAN_SFF_MASK);
  }
  out += '#';
  const std::uint8_t len = f.len > kMaxDataLen ? static_cast<std::uint8_t>(kMaxDataLen) : f.len;
  if (is_remote(f) && !is_error_frame(f)) {
    out += 'R';
    if (len > 0) out += kHexUpper[len];
  } else {
    for (std::size_t k = 0; k < len; ++k) {
      out += kHexUpper[f.data[k] >> 4];
      out += kHexUpper[f.data[k] & 0x0F];
    }
  }
  if (len == kMaxDataLen && f.len8_dlc > kMaxDataLen && f.len8_dlc <= 15) {
    out += '_';
    out += kHexUpper[f.len8_dlc];
  }
  return out;
}

Result<LogRecord> parse_log_line(std::string_view line) {
  if (line.ends_with("\r\n")) {
    line.remove_suffix(2);
  } else if (line.ends_with('\n')) {
    line.remove_suffix(1);
  }
  if (line.empty() || line.front() != '(') {
    return fail(ErrorCode::kInvalidInput, "column 1: expected '(' opening the timestamp (\"(sec.usec) can0 123#...\")");
  }
  std::size_t i = 1;
  std::int64_t sec = 0;
  const std::size_t sec_start = i;
  while (i < line.size() && line[i] >= '0' && line[i] <= '9') {
    if (i - sec_start >= 12) return fail(ErrorCode::kInvalidInput, "column {}: timestamp seconds too long", i + 1);
    sec = sec * 10 + (line[i] - '0');
    ++i;
  }
  if (i == sec_start) return fail(ErrorCode::kInvalidInput, "column {}: expected the timestamp's seconds", i + 1);
  if (i >= line.size() || line[i] != '.') return fail(ErrorCode::kInvalidInput, "column {}: expected '.' in the timestamp", i + 1);
  ++i;
  std::int64_t usec = 0;
  for (int k = 0; k < 6; ++k, ++i) {
    if (i >= line.size() || line[i] < '0' || line[i] > '9') {
      return fail(ErrorCode::kInvalidInput, "column {}: expected 6 digits of microseconds", i + 1);
    }
    usec = usec * 10 + (line[i] - '0');
  }
  if (i >= line.size() || line[i] != ')') return fail(ErrorCode::kInvalidInput, "column {}: expected ')' after the timestamp", i + 1);
  ++i;
  if (i >= line.size() || line[i] != ' ') return fail(ErrorCode::kInvalidInput, "column {}: expected one space", i + 1);
  ++i;
  const std::size_t name_end = line.find(' ', i);
  if (name_end == std::string_view::npos || name_end == i) {
    return fail(ErrorCode::kInvalidInput, "column {}: expected an interface name and a space before the frame", i + 1);
  }
  if (name_end - i >= 16) return fail(ErrorCode::kInvalidInput, "column {}: interface name longer than 15 characters", i + 1);
  LogRecord r;
  r.timestamp_us = sec * 1'000'000 + usec;
  r.interface = std::string(line.substr(i, name_end - i));
  const std::size_t frame_start = name_end + 1;
  auto frame = parse_frame(line.substr(frame_start));
  if (!frame) {
    return fail(frame.error().code, "frame at column {}: {}", frame_start + 1, frame.error().message);
  }
  r.frame = *frame;
  return r;
}

std::string format_log_line(const LogRecord& record) {
  CADRE_EXPECTS(record.timestamp_us >= 0);
  return fmt::format("({}.{:06}) {} {}", record.timestamp_us / 1'000'000, record.timestamp_us % 1'000'000,
                     record.interface, format_frame(record.frame));
}

}  // namespace cadre::can
