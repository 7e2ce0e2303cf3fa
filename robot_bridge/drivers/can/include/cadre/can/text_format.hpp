// can-utils text formats (cansend / candump -L / candump -l log files) for classic CAN frames.
//
//   parse_frame("123#DEADBEEF")      -> SFF 0x123, len 4, DE AD BE EF
//   parse_frame("12345678#11.22.33") -> EFF 0x12345678, len 3 ('.' may separate bytes)
//   parse_frame("123#R") / "123#R3"  -> RTR, len 0 / 3
//   parse_frame("20000040#0000000000000000") -> error frame, class bus-off
//   format_frame(f) == "123#DEADBEEF"        (uppercase hex; parse(format(f)) == f)
//   parse_log_line("(1699999999.123456) can0 123#DEADBEEF") -> {1699999999123456 us, "can0", frame}
//
// Conventions (linux-can/can-utils lib.c): 3 hex digits = standard id (at most 0x7FF here: the
// parser is stricter than cansend, which masks); 8 hex digits = extended id (at most 0x1FFFFFFF),
// or an error frame when bit 29 (CAN_ERR_FLAG) is set; data 0..8 bytes as hex pairs; `R[len]`
// for a remote frame; `_<hex>` after 8 data bytes = len8_dlc 9..F. CAN FD (`##`) is rejected.
// Every error is kInvalidInput (kTooLarge for more than 8 data bytes) and names the column
// (1-based) and what was expected. Pure functions: thread-safe.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "cadre/common/error.hpp"

namespace cadre::can {

[[nodiscard]] Result<can_frame> parse_frame(std::string_view text);
[[nodiscard]] std::string format_frame(const can_frame& frame);

struct LogRecord {
  std::int64_t timestamp_us = 0;  // seconds * 1e6 + microseconds
  std::string interface;
  can_frame frame{};
};
// "(<sec>.<usec>) <ifname> <frame>"; a trailing '\n' or "\r\n" is accepted, nothing else.
[[nodiscard]] Result<LogRecord> parse_log_line(std::string_view line);
[[nodiscard]] std::string format_log_line(const LogRecord& record);

}  // namespace cadre::can
