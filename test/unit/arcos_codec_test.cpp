// ARCOS codec: byte vectors built by hand from the notes (§1.2-§1.6), framing errors, streaming.
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/arcos/commands.hpp"
#include "cadre/arcos/odometry.hpp"
#include "cadre/arcos/packet.hpp"
#include "cadre/arcos/robot_params.hpp"
#include "cadre/arcos/sip.hpp"

namespace cadre::arcos {
namespace {

using Bytes = std::vector<std::uint8_t>;

// --- checksum and framing ------------------------------------------------------------------

TEST(ArcosChecksum, PairsAreBigEndianAndAnOddTailIsXored) {
  // payload 0B 3B 2C 01: 0x0B3B + 0x2C01 = 0x373C (VEL +300, notes §1.4)
  EXPECT_EQ(checksum(Bytes{0x0B, 0x3B, 0x2C, 0x01}), 0x373C);
  // payload 1D: one byte, XORed into the low byte of 0 -> 0x001D (STOP)
  EXPECT_EQ(checksum(Bytes{0x1D}), 0x001D);
  // payload 01 02 03: 0x0102, then 0x03 XORed -> 0x0101
  EXPECT_EQ(checksum(Bytes{0x01, 0x02, 0x03}), 0x0101);
  // pairs overflow 16 bits: 0xFFFF + 0x0002 = 0x10001 -> 0x0001
  EXPECT_EQ(checksum(Bytes{0xFF, 0xFF, 0x00, 0x02}), 0x0001);
}

TEST(ArcosFraming, EncodesCountIncludingTheChecksum) {
  auto f = encode_frame(Bytes{0x1D});
  ASSERT_TRUE(f);
  EXPECT_EQ(*f, (Bytes{0xFA, 0xFB, 0x03, 0x1D, 0x00, 0x1D}));
}

TEST(ArcosFraming, RejectsEmptyAndOversizedPayloads) {
  EXPECT_EQ(encode_frame(Bytes{}).error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(encode_frame(Bytes(kMaxPayload + 1, 0)).error().code, ErrorCode::kTooLarge);
  EXPECT_TRUE(encode_frame(Bytes(kMaxPayload, 0)));
}

TEST(ArcosFraming, DecodeRejectsACorruptedChecksumLowByte) {
  // STOP with checksum 00 1C instead of 00 1D. p2os's Check() would compare only the high byte.
  auto r = decode_frame(Bytes{0xFA, 0xFB, 0x03, 0x1D, 0x00, 0x1C});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("bad checksum"), std::string::npos) << r.error().message;
}

TEST(ArcosFraming, DecodeRejectsACorruptedChecksumHighByte) {
  auto r = decode_frame(Bytes{0xFA, 0xFB, 0x06, 0x0B, 0x3B, 0x2C, 0x01, 0x38, 0x3C});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("expected 373C"), std::string::npos) << r.error().message;
}

TEST(ArcosFraming, DecodeRejectsACountAboveTheLimit) {
  Bytes frame{0xFA, 0xFB, static_cast<std::uint8_t>(kMaxCount + 1)};
  frame.resize(3 + kMaxCount + 1, 0);
  auto r = decode_frame(frame);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("byte count 201"), std::string::npos) << r.error().message;
}

TEST(ArcosFraming, DecodeRejectsACountBelowThree) {
  auto r = decode_frame(Bytes{0xFA, 0xFB, 0x02, 0x00, 0x00});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("byte count 2"), std::string::npos);
}

TEST(ArcosFraming, ACountAbove127IsUnsignedNotNegative) {
  // AriaCoda #15: CONFIG replies have N = 0x89 = 137; a signed read made it negative.
  Bytes payload(135, 0x41);
  payload[0] = kConfigPacket;
  auto f = encode_frame(payload);
  ASSERT_TRUE(f);
  EXPECT_EQ((*f)[2], 0x89);
  auto p = decode_frame(*f);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->type, kConfigPacket);
  EXPECT_EQ(p->data.size(), 134u);
}

TEST(ArcosFraming, DecodeRejectsTrailingBytesAndAMissingHeader) {
  EXPECT_FALSE(decode_frame(Bytes{0xFA, 0xFB, 0x03, 0x1D, 0x00, 0x1D, 0x00}));
  EXPECT_FALSE(decode_frame(Bytes{0xFB, 0xFA, 0x03, 0x1D, 0x00, 0x1D}));
  EXPECT_FALSE(decode_frame(Bytes{0xFA, 0xFB, 0x03, 0x1D}));
}

// --- client commands: the table of notes §1.4, each byte computed by hand --------------------

struct CommandVector {
  const char* name;
  Bytes bytes;
  Bytes expected;
};

std::vector<CommandVector> command_vectors() {
  auto i = [](Command c, int v) { return *encode_command_int(c, v); };
  return {
      // bare command: FA FB 03 cmd, checksum = cmd (one byte, XORed into 0)
      {"SYNC0/PULSE", encode_command(Command::kPulse), {0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00}},
      {"SYNC1/OPEN", encode_command(Command::kOpen), {0xFA, 0xFB, 0x03, 0x01, 0x00, 0x01}},
      {"SYNC2/CLOSE", encode_command(Command::kClose), {0xFA, 0xFB, 0x03, 0x02, 0x00, 0x02}},
      {"STOP", encode_command(Command::kStop), {0xFA, 0xFB, 0x03, 0x1D, 0x00, 0x1D}},
      {"ESTOP", encode_command(Command::kEStop), {0xFA, 0xFB, 0x03, 0x37, 0x00, 0x37}},
      {"SETO", encode_command(Command::kSetO), {0xFA, 0xFB, 0x03, 0x07, 0x00, 0x07}},
      // int: cmd 3B lsb msb; checksum = (cmd<<8|3B) + (lsb<<8|msb)
      {"OPEN 1", i(Command::kOpen, 1), {0xFA, 0xFB, 0x06, 0x01, 0x3B, 0x01, 0x00, 0x02, 0x3B}},
      {"ENABLE 1", i(Command::kEnable, 1), {0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x01, 0x00, 0x05, 0x3B}},
      {"ENABLE 0", i(Command::kEnable, 0), {0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x00, 0x00, 0x04, 0x3B}},
      {"SONAR 1", i(Command::kSonar, 1), {0xFA, 0xFB, 0x06, 0x1C, 0x3B, 0x01, 0x00, 0x1D, 0x3B}},
      {"VEL +300", i(Command::kVel, 300), {0xFA, 0xFB, 0x06, 0x0B, 0x3B, 0x2C, 0x01, 0x37, 0x3C}},
      // negative: type 1B, magnitude 200 = C8 00; 0x0B1B + 0xC800 = 0xD31B
      {"VEL -200", i(Command::kVel, -200), {0xFA, 0xFB, 0x06, 0x0B, 0x1B, 0xC8, 0x00, 0xD3, 0x1B}},
      {"RVEL +30", i(Command::kRVel, 30), {0xFA, 0xFB, 0x06, 0x15, 0x3B, 0x1E, 0x00, 0x33, 0x3B}},
      {"RVEL -45", i(Command::kRVel, -45), {0xFA, 0xFB, 0x06, 0x15, 0x1B, 0x2D, 0x00, 0x42, 0x1B}},
      {"GRIPPER 1", i(Command::kGripper, 1), {0xFA, 0xFB, 0x06, 0x21, 0x3B, 0x01, 0x00, 0x22, 0x3B}},
      {"CONFIG 0", i(Command::kConfig, 0), {0xFA, 0xFB, 0x06, 0x12, 0x3B, 0x00, 0x00, 0x12, 0x3B}},
      // VEL2 L=+10 R=+10: (0x0A<<8|0x0A) = 0x0A0A sent LSB first; 0x203B + 0x0A0A = 0x2A45
      {"VEL2 10 10", *encode_vel2(10, 10), {0xFA, 0xFB, 0x06, 0x20, 0x3B, 0x0A, 0x0A, 0x2A, 0x45}},
      // VEL2 L=-1 R=+10: 0xFF0A as s16 = -246 -> 1B F6 00; 0x201B + 0xF600 = 0x1161B -> 0x161B
      {"VEL2 -1 10", *encode_vel2(-1, 10), {0xFA, 0xFB, 0x06, 0x20, 0x1B, 0xF6, 0x00, 0x16, 0x1B}},
      // string "ab": 03 2B 02 'a' 'b' NUL; 0x032B + 0x0261 + 0x6200 = 0x678C
      {"POLLING ab", *encode_command_string(Command::kPolling, "ab"),
       {0xFA, 0xFB, 0x08, 0x03, 0x2B, 0x02, 0x61, 0x62, 0x00, 0x67, 0x8C}},
  };
}

TEST(ArcosCommands, EveryVectorOfTheNotesIsReproduced) {
  for (const auto& v : command_vectors()) EXPECT_EQ(v.bytes, v.expected) << v.name;
}

TEST(ArcosCommands, EveryVectorDecodesBackToItsCommand) {
  for (const auto& v : command_vectors()) {
    auto p = decode_frame(v.expected);
    ASSERT_TRUE(p) << v.name << ": " << p.error().message;
    auto c = parse_client_command(*p);
    ASSERT_TRUE(c) << v.name << ": " << c.error().message;
    EXPECT_EQ(c->number, v.expected[3]) << v.name;
  }
  auto vel = parse_client_command(*decode_frame(*encode_command_int(Command::kVel, -200)));
  EXPECT_EQ(vel->int_arg, -200);
  auto str = parse_client_command(*decode_frame(*encode_command_string(Command::kPolling, "ab")));
  EXPECT_EQ(str->string_arg, "ab");
}

TEST(ArcosCommands, IntArgumentsBeyondTwoBytesAreRejected) {
  EXPECT_FALSE(encode_command_int(Command::kVel, 0x10000));
  EXPECT_FALSE(encode_command_int(Command::kVel, -0x10000));
  EXPECT_TRUE(encode_command_int(Command::kVel, -0xFFFF));
  EXPECT_FALSE(encode_vel2(128, 0));
  EXPECT_FALSE(encode_command_string(Command::kSay, std::string(kMaxStringArg + 1, 'x')));
}

TEST(ArcosCommands, ParseRejectsUnknownArgumentTypesAndTruncatedArguments) {
  EXPECT_FALSE(parse_client_command(Packet{11, {0x4C, 0x01, 0x00}}));
  EXPECT_FALSE(parse_client_command(Packet{11, {0x3B, 0x01}}));
  EXPECT_FALSE(parse_client_command(Packet{3, {0x2B, 0x05, 'a'}}));
}

// --- robot packets ---------------------------------------------------------------------------

// The SIP of notes §1.6 [computed]: x=1000, y=0, th=1024, l/r 100, 13.0 V, motors on,
// sonar #0=500 #1=4999, digin/out FF, battery x10 130, temperature -127.
const Bytes kNotesSip{0xFA, 0xFB, 0x2C, 0x32, 0xE8, 0x03, 0x00, 0x00, 0x00, 0x04, 0x64, 0x00, 0x64, 0x00, 0x82,
                      0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x02, 0x00, 0xF4, 0x01, 0x01, 0x87, 0x13, 0x00,
                      0x00, 0x00, 0xFF, 0xFF, 0x82, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x81, 0x00,
                      0x46, 0xBD};

TEST(ArcosSip, TheNotesExampleParsesFieldByField) {
  auto p = decode_frame(kNotesSip);
  ASSERT_TRUE(p) << p.error().message;
  auto s = parse_sip(*p);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(s->moving);
  EXPECT_EQ(s->x, 1000);
  EXPECT_EQ(s->y, 0);
  EXPECT_EQ(s->theta, 1024);
  EXPECT_EQ(s->left_vel, 100);
  EXPECT_EQ(s->right_vel, 100);
  EXPECT_EQ(s->battery, 130);
  EXPECT_TRUE(s->motors_enabled());
  EXPECT_FALSE(s->estop());
  ASSERT_EQ(s->sonars.size(), 2u);
  EXPECT_EQ(s->sonars[0], (SonarReading{0, 500}));
  EXPECT_EQ(s->sonars[1], (SonarReading{1, 4999}));
  EXPECT_EQ(s->digin, 0xFF);
  EXPECT_EQ(s->digout, 0xFF);
  EXPECT_EQ(s->battery_x10, 130);
  EXPECT_EQ(s->charge_state, 0);
  EXPECT_EQ(s->rot_vel, 0);
  EXPECT_EQ(s->temperature, -127);
  EXPECT_EQ(s->state_of_charge, 0);
}

TEST(ArcosSip, EncodeReproducesTheNotesExample) {
  StandardSip s;
  s.x = 1000;
  s.theta = 1024;
  s.left_vel = s.right_vel = 100;
  s.battery = 130;
  s.flags = kFlagMotorsEnabled;
  s.sonars = {{0, 500}, {1, 4999}};
  s.digin = s.digout = 0xFF;
  s.battery_x10 = 130;
  s.charge_state = 0;
  s.rot_vel = 0;
  s.fault_flags = 0;
  s.lat_vel = 0;
  s.temperature = -127;
  s.state_of_charge = 0;
  auto p = encode_sip(s);
  ASSERT_TRUE(p);
  EXPECT_EQ(*encode_packet(*p), kNotesSip);
}

TEST(ArcosSip, StallBumperAndFlagBitsAreDecoded) {
  StandardSip s;
  // low byte 0x05: left stall + rear bumper bit 1; high byte 0x03: right stall + front bumper 0
  s.stall_bumpers = 0x0305;
  s.flags = kFlagEStop | 0x0002;   // E-stop, sonar array 1
  auto back = parse_sip(*encode_sip(s));
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->left_stalled());
  EXPECT_TRUE(back->right_stalled());
  EXPECT_EQ(back->rear_bumpers(), 0x02);
  EXPECT_EQ(back->front_bumpers(), 0x01);
  EXPECT_TRUE(back->estop());
  EXPECT_FALSE(back->motors_enabled());
  EXPECT_EQ(back->sonar_arrays(), 0x01);
}

TEST(ArcosSip, TheTailIsOptionalFieldByField) {
  StandardSip s;
  auto p = *encode_sip(s);   // no tail at all
  auto back = parse_sip(p);
  ASSERT_TRUE(back);
  EXPECT_FALSE(back->battery_x10);
  p.data.push_back(0x83);    // one byte of BATTERYX10: not enough, ignored
  EXPECT_FALSE(parse_sip(p)->battery_x10);
  p.data.push_back(0x00);
  EXPECT_EQ(parse_sip(p)->battery_x10, 131);
  EXPECT_FALSE(parse_sip(p)->charge_state);
}

TEST(ArcosSip, ATruncatedSipOrASonarCountBeyondTheDataIsAnError) {
  auto p = decode_frame(kNotesSip).value();
  Packet cut{p.type, Bytes(p.data.begin(), p.data.begin() + 10)};
  EXPECT_FALSE(parse_sip(cut));
  Packet lying = p;
  lying.data[18] = 40;   // data[18] is the sonar count (after 18 bytes of fixed fields): 40, far more than the bytes left
  auto r = parse_sip(lying);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("40 sonar"), std::string::npos) << r.error().message;
  EXPECT_FALSE(parse_sip(Packet{0x20, {}}));
}

TEST(ArcosSync2, NameClassAndSubtypeAreThreeCStrings) {
  // 02 'A' 'M' 'R' 'I' 'S' 'i' 'm' 00 'P' 'i' 'o' 'n' 'e' 'e' 'r' 00 'p' '3' 'a' 't' 00
  Packet p{2, {'A', 'M', 'R', 'I', 'S', 'i', 'm', 0, 'P', 'i', 'o', 'n', 'e', 'e', 'r', 0, 'p', '3', 'a', 't', 0}};
  auto id = parse_sync2_reply(p);
  ASSERT_TRUE(id);
  EXPECT_EQ(*id, (RobotIdentity{"AMRISim", "Pioneer", "p3at"}));
  EXPECT_EQ(encode_sync2_reply(*id), p);
  EXPECT_FALSE(parse_sync2_reply(Packet{2, {'x', 0}}));
}

TEST(ArcosConfig, RoundTripsAndIsAbove127Bytes) {
  RobotConfig c;
  c.robot_type = "Pioneer";
  c.subtype = "p3at-sh";
  c.serial = "SIM";
  c.name = "emulated";
  c.trans_vel_max = 1200;
  c.rot_vel_max = 300;
  c.sip_cycle = 100;
  c.watchdog = 2000;
  c.reset_baud = 2;
  auto p = encode_config(c);
  ASSERT_TRUE(p);
  auto frame = encode_packet(*p);
  ASSERT_TRUE(frame);
  auto decoded = decode_frame(*frame);
  ASSERT_TRUE(decoded);
  auto back = parse_config(*decoded);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, c);
  Packet cut = *p;
  cut.data.resize(40);
  EXPECT_FALSE(parse_config(cut));
}

// --- the streaming decoder -------------------------------------------------------------------

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<Packet> drain(StreamDecoder& d, int* errors = nullptr) {
  std::vector<Packet> out;
  while (auto r = d.next()) {
    if (*r) out.push_back(**r);
    else if (errors) ++*errors;
  }
  return out;
}

TEST(ArcosStream, PacketsSplitAtEveryByteBoundaryAreReassembled) {
  const Bytes stream = concat({kNotesSip, encode_command(Command::kStop), kNotesSip});
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    StreamDecoder d;
    d.feed(std::span(stream).first(cut));
    auto got = drain(d);
    d.feed(std::span(stream).subspan(cut));
    auto rest = drain(d);
    got.insert(got.end(), rest.begin(), rest.end());
    ASSERT_EQ(got.size(), 3u) << "cut at " << cut;
    EXPECT_EQ(got[1].type, 0x1D);
  }
}

TEST(ArcosStream, OneByteAtATime) {
  const Bytes stream = concat({kNotesSip, kNotesSip});
  StreamDecoder d;
  std::vector<Packet> got;
  for (auto b : stream) {
    d.feed(Bytes{b});
    auto some = drain(d);
    got.insert(got.end(), some.begin(), some.end());
  }
  EXPECT_EQ(got.size(), 2u);
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(ArcosStream, GarbageBetweenPacketsIsSkipped) {
  // garbage includes a lone FA and an FA FB with a too-small count
  const Bytes stream = concat({{0x00, 0xFA, 0x11, 0xFB}, kNotesSip, {0xFA, 0xFB, 0x01, 0x42}, encode_command(Command::kStop)});
  StreamDecoder d;
  d.feed(stream);
  int errors = 0;
  auto got = drain(d, &errors);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].type, kSipStopped);
  EXPECT_EQ(got[1].type, 0x1D);
  EXPECT_EQ(errors, 1);
  EXPECT_EQ(d.stats().bad_count, 1u);
  EXPECT_GE(d.stats().skipped_bytes, 4u);
}

TEST(ArcosStream, ACorruptedFrameIsReportedAndTheNextOneStillDecodes) {
  Bytes bad = kNotesSip;
  bad[10] ^= 0x01;   // a flipped data bit: checksum no longer matches
  StreamDecoder d;
  d.feed(concat({bad, kNotesSip}));
  int errors = 0;
  auto got = drain(d, &errors);
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(errors, 1);
  EXPECT_EQ(d.stats().bad_checksum, 1u);
}

TEST(ArcosStream, AFrameHiddenInsideAFalseHeaderIsFound) {
  // FA FB C8 claims 200 bytes; a real STOP starts right after. Once 203 bytes are in, the false
  // frame fails its checksum and the STOP inside it is found.
  Bytes stream{0xFA, 0xFB, 0xC8};
  const Bytes stop = encode_command(Command::kStop);
  stream.insert(stream.end(), stop.begin(), stop.end());
  stream.resize(203, 0x00);
  StreamDecoder d;
  d.feed(stream);
  int errors = 0;
  auto got = drain(d, &errors);
  ASSERT_GE(got.size(), 1u);
  EXPECT_EQ(got[0].type, 0x1D);
  EXPECT_EQ(errors, 1);
}

TEST(ArcosStream, ACountAboveTheLimitIsRejectedWithoutWaiting) {
  StreamDecoder d;
  d.feed(Bytes{0xFA, 0xFB, 0xFF});
  auto r = d.next();
  ASSERT_TRUE(r.has_value());
  ASSERT_FALSE(*r);
  EXPECT_NE(r->error().message.find("byte count 255"), std::string::npos) << r->error().message;
}

// --- parameters and odometry -----------------------------------------------------------------

TEST(ArcosParams, SubtypePicksTheDistanceFactor) {
  EXPECT_DOUBLE_EQ(params_for_subtype("p3at")->dist_conv, 0.465);
  EXPECT_DOUBLE_EQ(params_for_subtype("P3AT-SH")->dist_conv, 1.0);
  auto guessed = params_for_subtype("p3at-xyz");
  ASSERT_TRUE(guessed);
  EXPECT_TRUE(guessed->guessed);
  auto unknown = params_for_subtype("box");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
}

TEST(ArcosOdometry, ForwardMotionAcrossThe15BitWrap) {
  Odometry odo(*params_for_subtype("p3at-sh"));
  odo.update(0x7F00, 0, 0);   // first SIP: signed 15-bit, so -256 mm
  EXPECT_DOUBLE_EQ(odo.pose().x(), -256.0);
  odo.update(0x7FFF, 0, 0);   // +255
  odo.update(0x0010, 0, 0);   // wraps: +17
  odo.update(0x8020, 0, 0);   // bit 15 set is masked away: +16
  EXPECT_DOUBLE_EQ(odo.pose().x(), -256.0 + 255 + 17 + 16);
}

TEST(ArcosOdometry, BackwardMotionAcrossZeroAndTheDistanceFactor) {
  Odometry odo(*params_for_subtype("p3at"));
  odo.update(0x0005, 0x0000, 0);
  odo.update(0x7FFB, 0xFFF6, 0);   // x: -10 units, y: -10 units (16-bit accumulator, 15 bits kept)
  EXPECT_NEAR(odo.pose().x(), (5 - 10) * 0.465, 1e-9);
  EXPECT_NEAR(odo.pose().y(), -10 * 0.465, 1e-9);
}

TEST(ArcosOdometry, HeadingWrapsAt4096AndStaysInMinusPiPi) {
  Odometry odo(*params_for_subtype("p3at-sh"));
  odo.update(0, 0, 4000);
  odo.update(0, 0, 50);   // +146 units across the wrap
  EXPECT_NEAR(odo.pose().z(), normalize_angle((4000 + 146) * 0.001534), 1e-9);
  for (int i = 0; i < 100; ++i) odo.update(0, 0, static_cast<std::int16_t>((50 + 100 * (i + 1)) % 4096));
  EXPECT_GT(odo.pose().z(), -3.1416);
  EXPECT_LE(odo.pose().z(), 3.1416);
}

TEST(ArcosOdometry, LongPatrolAccumulatesBeyondTheRawRange) {
  Odometry odo(*params_for_subtype("p3at-sh"));
  std::uint16_t raw = 0;
  odo.update(raw, 0, 0);
  for (int i = 0; i < 1000; ++i) {   // 1000 SIPs of 120 mm: 120 m, the raw counter wraps 3 times
    raw = static_cast<std::uint16_t>(raw + 120);
    odo.update(raw, 0, 0);
  }
  EXPECT_DOUBLE_EQ(odo.pose().x(), 120000.0);
  EXPECT_DOUBLE_EQ(odo.distance(), 120000.0);
}

}  // namespace
}  // namespace cadre::arcos
