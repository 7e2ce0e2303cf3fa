// can-utils compact and log formats: known vectors, round trips, and every rejection with its words.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cadre/can/frame.hpp"
#include "cadre/can/text_format.hpp"

namespace cadre::can {
namespace {

using ::testing::HasSubstr;

can_frame parsed(std::string_view text) {
  auto f = parse_frame(text);
  EXPECT_TRUE(f.has_value()) << text << ": " << (f ? "" : f.error().message);
  return f.value_or(can_frame{});
}

std::string error_of(std::string_view text) {
  auto f = parse_frame(text);
  EXPECT_FALSE(f.has_value()) << text << " parsed";
  return f ? std::string{} : f.error().message;
}

TEST(CanText, StandardFrameWithData) {
  const can_frame f = parsed("123#DEADBEEF");
  EXPECT_EQ(f.can_id, 0x123u);
  ASSERT_EQ(f.len, 4);
  EXPECT_EQ(f.data[0], 0xDE);
  EXPECT_EQ(f.data[3], 0xEF);
}

TEST(CanText, ExtendedIdSetsTheEffFlag) {
  const can_frame f = parsed("12345678#112233");
  EXPECT_EQ(f.can_id, 0x12345678u | CAN_EFF_FLAG);
  EXPECT_EQ(f.len, 3);
}

TEST(CanText, ShortExtendedIdIsStillExtendedWhenWrittenWithEightDigits) {
  EXPECT_EQ(parsed("00000123#").can_id, 0x123u | CAN_EFF_FLAG);
}

TEST(CanText, RemoteFramesWithAndWithoutLength) {
  const can_frame r = parsed("123#R");
  EXPECT_EQ(r.can_id, 0x123u | CAN_RTR_FLAG);
  EXPECT_EQ(r.len, 0);
  EXPECT_EQ(parsed("123#r3").len, 3);
}

TEST(CanText, LowercaseHexAndDotSeparators) {
  EXPECT_TRUE(same_frame(parsed("1ab#de.ad.be.ef"), parsed("1AB#DEADBEEF")));
}

TEST(CanText, EmptyDataIsLenZero) { EXPECT_EQ(parsed("7FF#").len, 0); }

TEST(CanText, ErrorFrameKeepsItsFlagAndNoEffFlag) {
  const can_frame f = parsed("20000040#0000000000000000");
  EXPECT_TRUE(is_error_frame(f));
  EXPECT_FALSE(is_extended(f));
  EXPECT_EQ(f.can_id & CAN_ERR_MASK, static_cast<canid_t>(CAN_ERR_BUSOFF));
}

TEST(CanText, Len8DlcSuffix) {
  const can_frame f = parsed("123#1122334455667788_E");
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.len8_dlc, 0xE);
  EXPECT_EQ(format_frame(f), "123#1122334455667788_E");
}

TEST(CanText, FormatIsUppercaseWithThreeOrEightDigitIds) {
  EXPECT_EQ(format_frame(make_frame(0x0A, {0xbe, 0xef})), "00A#BEEF");
  EXPECT_EQ(format_frame(make_frame(CAN_EFF_FLAG | 0x1ABCDEF, {})), "01ABCDEF#");
  EXPECT_EQ(format_frame(make_remote_frame(0x123, 5)), "123#R5");
  EXPECT_EQ(format_frame(make_remote_frame(0x123)), "123#R");
}

TEST(CanText, RoundTripOfEveryKind) {
  for (std::string_view text : {"123#DEADBEEF", "12345678#112233", "123#R", "123#R8", "000#0100", "7FF#",
                                "1FFFFFFF#0011223344556677", "20000004#0004000000000000",
                                "123#1122334455667788_9"}) {
    const can_frame f = parsed(text);
    EXPECT_EQ(format_frame(f), text);
    EXPECT_TRUE(same_frame(parsed(format_frame(f)), f)) << text;
  }
}

TEST(CanText, RejectsBadHexInTheDataNamingTheColumn) {
  const auto m = error_of("123#DEADBEEG");
  EXPECT_THAT(m, HasSubstr("column 12"));
  EXPECT_THAT(m, HasSubstr("'G' is not a hex digit"));
}

TEST(CanText, RejectsBadHexInTheId) { EXPECT_THAT(error_of("1x3#00"), HasSubstr("hex digit in the CAN id")); }

TEST(CanText, RejectsOddDigitCount) { EXPECT_THAT(error_of("123#ABC"), HasSubstr("odd number of hex digits")); }

TEST(CanText, RejectsMoreThanEightBytesAsTooLarge) {
  auto f = parse_frame("123#112233445566778899");
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().code, ErrorCode::kTooLarge);
  EXPECT_THAT(f.error().message, HasSubstr("payload too long"));
}

TEST(CanText, RejectsStandardIdAbove7FF) {
  EXPECT_THAT(error_of("800#00"), HasSubstr("out of range: a standard (3-digit) id is at most 0x7FF"));
}

TEST(CanText, RejectsExtendedIdWithFlagBits) {
  EXPECT_THAT(error_of("40000000#"), HasSubstr("out of range"));
  EXPECT_THAT(error_of("80000123#"), HasSubstr("out of range"));
}

TEST(CanText, RejectsIdsOfOtherLengths) {
  EXPECT_THAT(error_of("12#00"), HasSubstr("expected 3 (standard id) or 8"));
  EXPECT_THAT(error_of("1234#00"), HasSubstr("has 4 hex digits"));
}

TEST(CanText, RejectsMissingHashAndEmptyText) {
  EXPECT_THAT(error_of("123DEAD"), HasSubstr("'#' missing"));
  EXPECT_THAT(error_of(""), HasSubstr("empty"));
}

TEST(CanText, RejectsCanFd) { EXPECT_THAT(error_of("123##0112233"), HasSubstr("CAN FD")); }

TEST(CanText, RejectsMisplacedDotsAndTrailingText) {
  EXPECT_THAT(error_of("123#.11"), HasSubstr("'.' may only separate"));
  EXPECT_THAT(error_of("123#11."), HasSubstr("'.' may only separate"));
  EXPECT_THAT(error_of("123#11..22"), HasSubstr("'.' may only separate"));
  EXPECT_THAT(error_of("123#11 "), HasSubstr("not a hex digit"));
  EXPECT_THAT(error_of("123#R9"), HasSubstr("remote-frame length"));
  EXPECT_THAT(error_of("123#R1x"), HasSubstr("unexpected 'x'"));
}

TEST(CanText, RejectsLen8DlcOnShortFramesAndBadDlc) {
  EXPECT_THAT(error_of("123#11_9"), HasSubstr("unexpected '_'"));
  EXPECT_THAT(error_of("123#1122334455667788_8"), HasSubstr("DLC digit 9..F"));
  EXPECT_THAT(error_of("123#1122334455667788_9A"), HasSubstr("DLC digit 9..F"));
}

TEST(CanText, RejectsRemoteErrorFrames) { EXPECT_THAT(error_of("20000004#R"), HasSubstr("error frame cannot be")); }

TEST(CanText, NonPrintableBytesAreShownAsHex) { EXPECT_THAT(error_of("123#1\x01"), HasSubstr("byte 0x01")); }

TEST(CanLog, ParsesCandumpLogLine) {
  auto r = parse_log_line("(1699999999.123456) can0 123#DEADBEEF\n");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->timestamp_us, 1699999999123456);
  EXPECT_EQ(r->interface, "can0");
  EXPECT_EQ(format_frame(r->frame), "123#DEADBEEF");
}

TEST(CanLog, RoundTrip) {
  for (std::string_view line : {"(1699999999.123456) can0 123#DEADBEEF", "(0.000001) vcan0 12345678#R",
                                "(42.500000) any 20000040#0000000000000000"}) {
    auto r = parse_log_line(line);
    ASSERT_TRUE(r) << line << ": " << r.error().message;
    EXPECT_EQ(format_log_line(*r), line);
  }
}

TEST(CanLog, RejectionsNameWhatWasExpected) {
  auto m = [](std::string_view line) {
    auto r = parse_log_line(line);
    EXPECT_FALSE(r) << line;
    return r ? std::string{} : r.error().message;
  };
  EXPECT_THAT(m("1699999999.123456 can0 123#00"), HasSubstr("expected '('"));
  EXPECT_THAT(m("(1699999999.1234) can0 123#00"), HasSubstr("6 digits of microseconds"));
  EXPECT_THAT(m("(1.000000)can0 123#00"), HasSubstr("expected one space"));
  EXPECT_THAT(m("(1.000000) can0"), HasSubstr("interface name"));
  EXPECT_THAT(m("(1.000000) can0 123#0G"), HasSubstr("frame at column 17"));
  EXPECT_THAT(m("(1.000000) averyveryverylongname 123#00"), HasSubstr("longer than 15"));
}

}  // namespace
}  // namespace cadre::can
