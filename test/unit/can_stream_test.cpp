// The FrameStream seam: frames over the seqpacket pipe, the user-space CAN_RAW filter rule,
// malformed records, error frames, and the real CAN_RAW socket's clear error on this kernel.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "cadre/can/frame.hpp"
#include "cadre/can/frame_stream.hpp"
#include "cadre/can/text_format.hpp"

namespace cadre::can {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

FramePipe pipe_or_die(StreamFilters filters = {}) {
  auto p = make_frame_pipe(std::move(filters));
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message);
  return std::move(*p);
}

std::optional<can_frame> receive_now(FrameStream& s) {
  auto got = s.receive(0ms);
  EXPECT_TRUE(got.has_value()) << (got ? "" : got.error().message);
  return got ? *got : std::nullopt;
}

TEST(CanPipe, EveryKindOfFrameCrossesIntact) {
  auto pipe = pipe_or_die(StreamFilters{receive_all_filter(), CAN_ERR_MASK});
  const can_frame frames[] = {make_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}),
                              make_frame(CAN_EFF_FLAG | 0x1FFFFFFF, {1, 2, 3, 4, 5, 6, 7, 8}),
                              make_remote_frame(0x7FF, 3), make_frame(0x000, {}),
                              make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0})};
  for (const auto& f : frames) ASSERT_TRUE(pipe.node->send(f));
  for (const auto& f : frames) {
    auto got = receive_now(*pipe.host);
    ASSERT_TRUE(got.has_value());
    EXPECT_TRUE(same_frame(*got, f)) << format_frame(*got) << " != " << format_frame(f);
    EXPECT_EQ(std::memcmp(&*got, &f, sizeof f), 0) << "all 16 bytes, padding included";
  }
}

TEST(CanPipe, BothDirectionsWork) {
  auto pipe = pipe_or_die();
  ASSERT_TRUE(pipe.host->send(make_frame(0x000, {0x01, 0x00})));
  auto got = receive_now(*pipe.node);
  ASSERT_TRUE(got);
  EXPECT_EQ(format_frame(*got), "000#0100");
}

TEST(CanPipe, ReceiveTimesOutWithNothingQueued) {
  auto pipe = pipe_or_die();
  auto got = pipe.host->receive(1ms);
  ASSERT_TRUE(got);
  EXPECT_FALSE(got->has_value());
}

TEST(CanPipe, RefusesToSendAFrameLongerThanEightBytes) {
  auto pipe = pipe_or_die();
  can_frame f = make_frame(0x123, {});
  f.len = 9;
  auto sent = pipe.host->send(f);
  ASSERT_FALSE(sent);
  EXPECT_EQ(sent.error().code, ErrorCode::kInvalidInput);
}

TEST(CanPipe, AClosedPeerIsAClearError) {
  auto pipe = pipe_or_die();
  pipe.node.reset();
  auto got = pipe.host->receive(0ms);
  ASSERT_FALSE(got);
  EXPECT_THAT(got.error().message, HasSubstr("other end is closed"));
  auto sent = pipe.host->send(make_frame(0x1, {}));
  ASSERT_FALSE(sent);
  EXPECT_THAT(sent.error().message, HasSubstr("other end is closed"));
}

TEST(CanPipe, RecordsThatAreNotOneFrameAreErrorsAndTheStreamGoesOn) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
  auto host = adopt_frame_fd(sv[0], "test");
  const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
  ASSERT_EQ(::write(sv[1], junk, sizeof junk), 5);
  std::uint8_t fd_frame[CANFD_MTU] = {};
  ASSERT_EQ(::write(sv[1], fd_frame, sizeof fd_frame), static_cast<ssize_t>(sizeof fd_frame));
  can_frame too_long = make_frame(0x10, {});
  too_long.len = 15;
  ASSERT_EQ(::write(sv[1], &too_long, sizeof too_long), static_cast<ssize_t>(sizeof too_long));
  const can_frame good = make_frame(0x42, {7});
  ASSERT_EQ(::write(sv[1], &good, sizeof good), static_cast<ssize_t>(sizeof good));

  auto a = host->receive(0ms);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, ErrorCode::kInvalidInput);
  EXPECT_THAT(a.error().message, HasSubstr("record of 5 bytes"));
  auto b = host->receive(0ms);
  ASSERT_FALSE(b);
  EXPECT_THAT(b.error().message, HasSubstr("CAN FD"));
  auto c = host->receive(0ms);
  ASSERT_FALSE(c);
  EXPECT_THAT(c.error().message, HasSubstr("len 15"));
  auto d = receive_now(*host);
  ASSERT_TRUE(d);
  EXPECT_TRUE(same_frame(*d, good));
  ::close(sv[1]);
}

TEST(CanFilter, ExactSffMaskExcludesExtendedAndRemoteLookalikes) {
  const can_filter only_123[] = {{0x123, kSffExactMask}};
  EXPECT_TRUE(passes_filters(only_123, make_frame(0x123, {})));
  EXPECT_FALSE(passes_filters(only_123, make_frame(CAN_EFF_FLAG | 0x1000123, {})));
  EXPECT_FALSE(passes_filters(only_123, make_remote_frame(0x123)));
  EXPECT_FALSE(passes_filters(only_123, make_frame(0x124, {})));
}

TEST(CanFilter, PlainSffMaskLetsExtendedLookalikesThrough) {
  // The kernel documentation's warning: without CAN_EFF_FLAG in the mask EFF 0xXXXXX123 passes.
  const can_filter loose[] = {{0x123, CAN_SFF_MASK}};
  EXPECT_TRUE(passes_filters(loose, make_frame(CAN_EFF_FLAG | 0x1000123, {})));
}

TEST(CanFilter, InvertedFilterAndOrOfFilters) {
  const can_filter not_700s[] = {{0x700 | CAN_INV_FILTER, 0x780}};
  EXPECT_FALSE(passes_filters(not_700s, make_frame(0x710, {})));
  EXPECT_TRUE(passes_filters(not_700s, make_frame(0x190, {})));
  const can_filter two[] = {{0x190, CAN_SFF_MASK}, {0x191, CAN_SFF_MASK}};
  EXPECT_TRUE(passes_filters(two, make_frame(0x191, {})));
  EXPECT_FALSE(passes_filters(two, make_frame(0x192, {})));
}

TEST(CanFilter, NoFiltersPassNothingAndErrorFramesNeedTheErrorMask) {
  EXPECT_FALSE(passes_filters({}, make_frame(0x1, {})));
  const can_frame busoff = make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_FALSE(passes_filters(receive_all_filter(), busoff));
  EXPECT_FALSE(passes_error_mask(0, busoff));
  EXPECT_FALSE(passes_error_mask(CAN_ERR_ACK, busoff));
  EXPECT_TRUE(passes_error_mask(CAN_ERR_BUSOFF | CAN_ERR_ACK, busoff));
}

TEST(CanPipe, HostFiltersApplyInUserSpace) {
  auto pipe = pipe_or_die(StreamFilters{{{0x190, kSffExactMask}}, CAN_ERR_BUSOFF});
  ASSERT_TRUE(pipe.node->send(make_frame(0x710, {0x05})));
  ASSERT_TRUE(pipe.node->send(make_frame(CAN_ERR_FLAG | CAN_ERR_ACK, {0, 0, 0, 0, 0, 0, 0, 0})));
  ASSERT_TRUE(pipe.node->send(make_frame(0x190, {1})));
  ASSERT_TRUE(pipe.node->send(make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0})));
  auto first = receive_now(*pipe.host);
  ASSERT_TRUE(first);
  EXPECT_EQ(format_frame(*first), "190#01");
  auto second = receive_now(*pipe.host);
  ASSERT_TRUE(second);
  EXPECT_TRUE(is_error_frame(*second));
  EXPECT_FALSE(receive_now(*pipe.host).has_value());
}

TEST(CanPipe, ErrorFramesAreNotDeliveredByDefault) {
  auto pipe = pipe_or_die();
  ASSERT_TRUE(pipe.node->send(make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_FALSE(receive_now(*pipe.host).has_value());
}

TEST(CanErrorFrame, DecodesControllerStateAndCounters) {
  const can_frame f = make_frame(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT,
                                 {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 128, 3});
  const BusError e = decode_error_frame(f);
  EXPECT_EQ(e.tx_errors, 128);
  EXPECT_EQ(e.rx_errors, 3);
  EXPECT_EQ(e.text, "controller: tx-passive; tx errors 128, rx errors 3");
}

TEST(CanErrorFrame, DecodesBusOffAckAndProtocol) {
  EXPECT_EQ(decode_error_frame(make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {})).text, "bus-off");
  EXPECT_THAT(decode_error_frame(make_frame(CAN_ERR_FLAG | CAN_ERR_ACK, {})).text, HasSubstr("no ack"));
  EXPECT_EQ(decode_error_frame(make_frame(CAN_ERR_FLAG | CAN_ERR_PROT, {0, 0, CAN_ERR_PROT_STUFF, 0, 0, 0, 0, 0})).text,
            "protocol violation: bit stuffing");
  EXPECT_EQ(decode_error_frame(make_frame(CAN_ERR_FLAG, {})).text, "error frame with no class bits");
}

// The real socket. This kernel has no AF_CAN: opening must fail with a message that says so.
TEST(CanRawSocket, OpeningWithoutKernelCanSupportIsAClearError) {
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe >= 0) {
    ::close(probe);
    GTEST_SKIP() << "this kernel has AF_CAN/CAN_RAW, so the 'no SocketCAN' error cannot be observed here";
  }
  const int probe_errno = errno;
  auto stream = open_can_raw(CanRawOptions{.interface = "can0"});
  ASSERT_FALSE(stream.has_value()) << "CAN_RAW opened although socket(PF_CAN) failed";
  EXPECT_EQ(stream.error().code, ErrorCode::kIo);
  const std::string& m = stream.error().message;
  EXPECT_THAT(m, HasSubstr("can0"));
  if (probe_errno == EAFNOSUPPORT) {
    EXPECT_THAT(m, HasSubstr("no SocketCAN (AF_CAN) support"));
    EXPECT_THAT(m, HasSubstr("EAFNOSUPPORT"));
  } else if (probe_errno == EPROTONOSUPPORT) {
    EXPECT_THAT(m, HasSubstr("no CAN_RAW protocol"));
  } else {
    EXPECT_THAT(m, HasSubstr(::strerrorname_np(probe_errno)));
  }
}

TEST(CanRawSocket, InterfaceNameIsCheckedBeforeTheKernelIsAsked) {
  auto empty = open_can_raw(CanRawOptions{.interface = ""});
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidInput);
  auto too_long = open_can_raw(CanRawOptions{.interface = "a-very-long-ifname"});
  ASSERT_FALSE(too_long);
  EXPECT_THAT(too_long.error().message, HasSubstr("longer than 15"));
  auto slash = open_can_raw(CanRawOptions{.interface = "can/0"});
  ASSERT_FALSE(slash);
  EXPECT_EQ(slash.error().code, ErrorCode::kInvalidInput);
}

TEST(CanRawSocket, TooManyFiltersIsTooLarge) {
  CanRawOptions o{.interface = "can0"};
  o.filters.assign(513, can_filter{0, 0});
  auto s = open_can_raw(o);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kTooLarge);
}

}  // namespace
}  // namespace cadre::can
