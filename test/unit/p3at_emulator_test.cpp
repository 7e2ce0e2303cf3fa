// The P3-AT emulator as a MobileSim stand-in (issue 13 §4), through its stream seam: a raw ARCOS
// client on the other end of a socketpair (or a TCP socket through SimServer) sends the bytes an
// ARIA program would and reads the SIPs, CONFIG and EOFs back. Position and heading commands
// (MOVE, HEAD, DHEAD), the session's limits (SETV, SETRV, SETA, SETRA), sonar at the start,
// CONFIG's fields, the SIP period, and the safety rules (a dropped or closed network session stops
// the motors, a cut link loses bytes, the watchdog). And cadre-bridge's own BaseDriver against
// the same cases. Simulated time (10 ms steps) except the one SIP-period test on a real server.
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/arcos/commands.hpp"
#include "cadre/arcos/sip.hpp"
#include "cadre/arcos/transport.hpp"
#include "cadre/p3at_emulator/emulator.hpp"
#include "cadre/sim_world/server.hpp"
#include "cadre/sim_world/world.hpp"

namespace cadre::p3at_emulator {
namespace {

using namespace std::chrono_literals;
using arcos::Command;
using arcos::Packet;

const TimePoint kT0 = TimePoint{} + std::chrono::hours(1);
constexpr double kPi = std::numbers::pi;
double deg(double rad) { return rad * 180.0 / kPi; }

std::vector<std::uint8_t> cmd(Command c) { return arcos::encode_command(c); }
std::vector<std::uint8_t> cmd(Command c, int v) { return *arcos::encode_command_int(c, v); }

// The client's end: writes frames, reads what the robot sent (SIPs, echoes, CONFIG) and EOF.
class RawClient {
 public:
  explicit RawClient(arcos::UniqueFd fd) : fd_(fd.get()), link_(std::move(fd), "client") {}
  bool send(const std::vector<std::uint8_t>& frame) { return link_.write(frame).has_value(); }
  // Everything readable now; eof() once the robot closed its end.
  std::vector<Packet> read() {
    std::vector<Packet> out;
    std::array<std::uint8_t, 512> buf{};
    for (;;) {
      auto n = link_.read(buf, arcos::Millis{0});
      if (!n) {
        eof_ = true;
        break;
      }
      if (*n == 0) break;
      dec_.feed(std::span(buf).first(*n));
    }
    while (auto r = dec_.next()) {
      if (*r) out.push_back(**r);
    }
    return out;
  }
  [[nodiscard]] bool eof() const { return eof_; }
  [[nodiscard]] int fd() const { return fd_; }

 private:
  int fd_;
  arcos::FdTransport link_;
  arcos::StreamDecoder dec_;
  bool eof_ = false;
};

bool is_sip(const Packet& p) { return p.type == arcos::kSipStopped || p.type == arcos::kSipMoving; }

// One emulator and its current client, stepped in 10 ms steps of simulated time.
class Rig {
 public:
  explicit Rig(EmulatorConfig cfg = {}, LinkKind kind = LinkKind::kNetwork) : robot_(std::move(cfg), kT0), kind_(kind) {
    plug();
  }
  // A new client (the previous one, if any, stays open until dropped).
  RawClient& plug() {
    auto pair = arcos::make_socketpair();
    EXPECT_TRUE(pair);
    robot_.attach(std::move(pair->a), kind_);
    client_ = std::make_unique<RawClient>(std::move(pair->b));
    return *client_;
  }
  void unplug() { client_.reset(); }   // the client process is gone: its socket closes

  // Steps to now + d; `pulse` sends a PULSE every 200 ms as ARIA's keep-alive would.
  void run_for(std::chrono::milliseconds d, bool pulse = true) {
    const TimePoint end = t_ + d;
    while (t_ < end) {
      t_ += 10ms;
      if (pulse && client_ && (t_ - kT0) % 200ms == 0ms) client_->send(cmd(Command::kPulse));
      robot_.step(t_);
      collect();
    }
  }
  bool run_until(std::chrono::milliseconds limit, const std::function<bool()>& done, bool pulse = true) {
    const TimePoint end = t_ + limit;
    while (t_ < end) {
      run_for(10ms, pulse);
      if (done()) return true;
    }
    return false;
  }
  void collect() {
    if (!client_) return;
    for (auto& p : client_->read()) {
      if (is_sip(p)) {
        auto s = arcos::parse_sip(p);
        EXPECT_TRUE(s);
        if (s) sips_.push_back(*s);
      } else {
        others_.push_back(p);
      }
    }
  }
  // SYNC0, SYNC1, SYNC2 (each answered), OPEN, then ENABLE 1; true when SIPs flow.
  bool open(bool enable = true) {
    others_.clear();
    for (std::uint8_t n : {arcos::kSync0, arcos::kSync1, arcos::kSync2}) {
      client_->send(arcos::encode_command_raw(n));
      run_for(10ms, false);
      if (others_.empty() || others_.back().type != n) return false;
    }
    client_->send(cmd(Command::kOpen));
    if (enable) client_->send(cmd(Command::kEnable, 1));
    sips_.clear();
    run_for(200ms);
    return !sips_.empty() && robot_.is_open();
  }
  // The SIP's odometry (mm, mm, deg) of the newest SIP (p3at-sh: 1 mm per unit).
  [[nodiscard]] Eigen::Vector3d odometry() const {
    const auto& s = sips_.back();
    return {static_cast<std::int16_t>(s.x) * 1.0, static_cast<std::int16_t>(s.y) * 1.0,
            s.theta * 360.0 / 4096.0};
  }

  P3atEmulator robot_;
  LinkKind kind_;
  std::unique_ptr<RawClient> client_;
  TimePoint t_ = kT0;
  std::vector<arcos::StandardSip> sips_;
  std::vector<Packet> others_;
};

// --- MOVE, HEAD, DHEAD, SETV, SETRV, SETA, SETRA -----------------------------------------------------

TEST(P3atEmulatorMotion, Move500DrivesExactly500mmAtMostAtTheMaxVelocityThenStops) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kMove, 500));
  double peak = 0.0;
  rig.run_until(5s, [&] {
    peak = std::max(peak, rig.robot_.velocity());
    return !rig.robot_.move_pending();
  });
  EXPECT_FALSE(rig.robot_.move_pending());
  EXPECT_NEAR(rig.robot_.pose().x(), 500.0, 0.5);
  EXPECT_NEAR(rig.robot_.pose().y(), 0.0, 1e-6);
  EXPECT_GT(peak, 100.0);
  EXPECT_LE(peak, rig.robot_.max_velocity());
  rig.run_for(300ms);
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  EXPECT_NEAR(rig.odometry().x(), 500.0, 1.0);   // what the client's odometry says
  EXPECT_EQ(rig.sips_.back().left_vel, 0);
  // Backwards.
  rig.client_->send(cmd(Command::kMove, -300));
  EXPECT_TRUE(rig.run_until(5s, [&] { return !rig.robot_.move_pending(); }));
  EXPECT_NEAR(rig.robot_.pose().x(), 200.0, 0.5);
}

TEST(P3atEmulatorMotion, MoveFollowsSetvAndSetaAsATrapezoid) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kSetV, 200));
  rig.client_->send(cmd(Command::kSetA, 100));    // acceleration
  rig.client_->send(cmd(Command::kSetA, -100));   // deceleration
  rig.client_->send(cmd(Command::kMove, 1000));
  rig.run_for(1010ms);
  EXPECT_NEAR(rig.robot_.velocity(), 100.0, 2.0);   // 1 s at 100 mm/s^2
  double peak = 0.0;
  const TimePoint start = rig.t_ - 1010ms;
  ASSERT_TRUE(rig.run_until(10s, [&] {
    peak = std::max(peak, rig.robot_.velocity());
    return !rig.robot_.move_pending();
  }));
  EXPECT_NEAR(peak, 200.0, 1e-6);
  // 2 s up (200 mm), 3 s at 200 mm/s (600 mm), 2 s down (200 mm).
  EXPECT_NEAR(std::chrono::duration<double>(rig.t_ - start).count(), 7.0, 0.15);
  EXPECT_NEAR(rig.robot_.pose().x(), 1000.0, 0.5);
}

TEST(P3atEmulatorMotion, VelCancelsAMoveAndIsCappedBySetv) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kMove, 5000));
  rig.run_for(500ms);
  ASSERT_TRUE(rig.robot_.move_pending());
  rig.client_->send(cmd(Command::kSetV, 250));
  rig.client_->send(cmd(Command::kVel, 600));
  rig.run_for(100ms);
  EXPECT_FALSE(rig.robot_.move_pending());
  EXPECT_EQ(rig.robot_.commanded_v(), 250.0);
  rig.client_->send(cmd(Command::kStop));
  rig.run_for(100ms);
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
}

TEST(P3atEmulatorMotion, HeadTurnsToAnAbsoluteOdometryHeadingTheShorterWay) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kHead, 90));
  ASSERT_TRUE(rig.run_until(5s, [&] { return !rig.robot_.heading_pending(); }));
  EXPECT_NEAR(deg(rig.robot_.pose().z()), 90.0, 0.01);
  rig.run_for(200ms);
  EXPECT_NEAR(rig.odometry().z(), 90.0, 0.2);
  // From 90 to 350 the shorter way is clockwise (through 0), not 260 deg counterclockwise.
  rig.client_->send(cmd(Command::kHead, 350));
  double min_w = 0.0;
  ASSERT_TRUE(rig.run_until(5s, [&] {
    min_w = std::min(min_w, rig.robot_.rot_velocity());
    return !rig.robot_.heading_pending();
  }));
  EXPECT_LT(min_w, 0.0);
  EXPECT_NEAR(deg(rig.robot_.pose().z()), -10.0, 0.01);
  EXPECT_NEAR(rig.robot_.pose().head<2>().norm(), 0.0, 1e-9);   // turned in place
  // HEAD is in the odometry frame: after SETO the current heading is 0.
  rig.client_->send(cmd(Command::kSetO));
  rig.client_->send(cmd(Command::kHead, 45));
  ASSERT_TRUE(rig.run_until(5s, [&] { return !rig.robot_.heading_pending(); }));
  EXPECT_NEAR(deg(rig.robot_.pose().z()), 35.0, 0.01);
}

TEST(P3atEmulatorMotion, DheadTurnsByARelativeHeadingAndSetrvCapsTheTurn) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kSetRv, 20));
  rig.client_->send(cmd(Command::kDHead, -45));
  double peak = 0.0;
  const TimePoint start = rig.t_;
  ASSERT_TRUE(rig.run_until(10s, [&] {
    peak = std::max(peak, std::abs(rig.robot_.rot_velocity()));
    return !rig.robot_.heading_pending();
  }));
  EXPECT_NEAR(deg(rig.robot_.pose().z()), -45.0, 0.01);
  EXPECT_NEAR(deg(peak), 20.0, 1e-6);
  EXPECT_GT(rig.t_ - start, 2250ms);   // 45 deg at no more than 20 deg/s
  rig.client_->send(cmd(Command::kDHead, -45));
  ASSERT_TRUE(rig.run_until(10s, [&] { return !rig.robot_.heading_pending(); }));
  EXPECT_NEAR(deg(rig.robot_.pose().z()), -90.0, 0.01);
  rig.client_->send(cmd(Command::kRVel, 100));   // RVEL is capped by SETRV too
  rig.run_for(50ms);
  EXPECT_NEAR(deg(rig.robot_.commanded_w()), 20.0, 1e-9);
}

TEST(P3atEmulatorMotion, SetraProfilesTheTurnAndMoveAndHeadRunTogether) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kSetRa, 30));
  rig.client_->send(cmd(Command::kHead, 90));
  rig.client_->send(cmd(Command::kMove, 300));
  rig.run_for(1010ms);
  EXPECT_NEAR(deg(rig.robot_.rot_velocity()), 30.0, 1.0);   // 1 s at 30 deg/s^2
  EXPECT_TRUE(rig.robot_.move_pending());
  ASSERT_TRUE(rig.run_until(10s, [&] { return !rig.robot_.heading_pending() && !rig.robot_.move_pending(); }));
  EXPECT_NEAR(deg(rig.robot_.pose().z()), 90.0, 0.01);
  EXPECT_GT(rig.robot_.pose().y(), 50.0);   // the path bent while turning
}

TEST(P3atEmulatorMotion, WithVelocityRampsSetaLimitsVel) {
  EmulatorConfig cfg;
  cfg.ramp_velocity_commands = true;
  Rig rig(cfg);
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kVel, 600));
  rig.run_for(510ms);
  EXPECT_NEAR(rig.robot_.velocity(), 150.0, 4.0);   // 300 mm/s^2 for 0.5 s
  rig.client_->send(cmd(Command::kSetA, 1200));     // capped at TransAccelTop 1000
  rig.run_for(200ms);
  EXPECT_NEAR(rig.robot_.velocity(), 150.0 + 1000.0 * 0.2, 12.0);
}

// --- sonar, CONFIG, SIP period ---------------------------------------------------------------------

TEST(P3atEmulatorSession, SonarIsOnFromTheStartOfASession) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  EXPECT_TRUE(rig.robot_.sonar_enabled());
  EXPECT_EQ(rig.robot_.commands_received(static_cast<std::uint8_t>(Command::kSonar)), 0);
  EXPECT_NE(rig.sips_.back().flags & 0x0006, 0);
  EXPECT_FALSE(rig.sips_.back().sonars.empty());
  rig.client_->send(cmd(Command::kSonar, 0));
  rig.run_for(300ms);
  EXPECT_TRUE(rig.sips_.back().sonars.empty());
}

TEST(P3atEmulatorSession, ConfigReportsAccelerationLimitsPwmMaxAndAFirmwareString) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kSetA, 500));
  rig.client_->send(cmd(Command::kSetRv, 120));
  rig.client_->send(cmd(Command::kConfig, 0));
  rig.run_for(20ms);
  auto it = std::find_if(rig.others_.begin(), rig.others_.end(), [](const Packet& p) { return p.type == arcos::kConfigPacket; });
  ASSERT_NE(it, rig.others_.end());
  auto c = arcos::parse_config(*it);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->serial, "SIM");
  EXPECT_EQ(c->trans_accel_top, 1000);
  EXPECT_EQ(c->rot_accel_top, 300);
  EXPECT_EQ(c->pwm_max, 1000);
  EXPECT_EQ(c->trans_accel, 500);   // SETA's value
  EXPECT_EQ(c->trans_decel, 300);
  EXPECT_EQ(c->rot_accel, 100);
  EXPECT_EQ(c->rot_decel, 100);
  EXPECT_EQ(c->rot_vel_max, 120);   // SETRV's value
  EXPECT_EQ(c->trans_vel_max, 1200);
  EXPECT_EQ(c->trans_vel_top, 1200);
  EXPECT_EQ(c->sip_cycle, 100);
  // After ResetBaud: GyroType u8, DriftFactor s16, Aux2Baud, Aux3Baud u8, TicksMM, ShutdownVoltage
  // u16, then the firmware string (NUL-terminated), the packet's last field.
  const std::string fw = "S.cadre-sim ARCOS 1.0";
  const auto& d = it->data;
  ASSERT_GT(d.size(), fw.size() + 1);
  EXPECT_EQ(d.back(), 0);
  EXPECT_EQ(std::string(d.end() - 1 - static_cast<long>(fw.size()), d.end() - 1), fw);
  EXPECT_EQ(d[d.size() - fw.size() - 3], 105);   // ShutdownVoltage low byte, before the string
}

TEST(P3atEmulatorSession, SipsComeEverySipPeriodWhenSteppedAtNextDue) {
  P3atEmulator robot(EmulatorConfig{.start_open = true}, kT0);
  auto pair = arcos::make_socketpair();
  ASSERT_TRUE(pair);
  robot.attach(std::move(pair->a), LinkKind::kNetwork);
  RawClient client(std::move(pair->b));
  TimePoint t = kT0;
  robot.step(t);
  std::vector<TimePoint> when;
  for (int i = 0; i < 30; ++i) {
    // A caller on a 20 ms tick that wakes for next_due() in between (cadre-sim's loop), with its
    // tick phase off by 7 ms: the SIPs still come exactly every 100 ms.
    const TimePoint tick = t + 20ms - (i % 3 == 0 ? 7ms : 0ms);
    t = std::min(tick, robot.next_due());
    const auto before = robot.sips_sent();
    robot.step(t);
    if (robot.sips_sent() != before) when.push_back(t);
  }
  ASSERT_GE(when.size(), 4u);
  for (std::size_t i = 1; i < when.size(); ++i) EXPECT_EQ(when[i] - when[i - 1], 100ms);
  EXPECT_EQ(robot.next_due(), when.back() + 100ms);
}

// cadre-sim itself: its loop wakes for each SIP, so over TCP they arrive every 100 ms, not at
// 80/100/120 ms (the 20 ms tick). Real time: generous bounds for a loaded machine.
TEST(P3atEmulatorSession, CadreSimSendsSipsAtASteadyPeriodOverTcp) {
  auto spec = sim_world::parse_world(
      "world: sip\narea: [[0, 0], [10, 0], [10, 10], [0, 10]]\nsafe_zone: [[8, 0], [10, 0], [10, 2], [8, 2]]\n"
      "robots:\n  - {id: r1, start: [5, 5, 0], devices: [base]}\n",
      "");
  ASSERT_TRUE(spec) << spec.error().message;
  sim_world::World world(std::move(*spec), std::chrono::steady_clock::now());
  const int port = 29000 + static_cast<int>(::getpid() % 2000);
  const std::string run_dir = "/tmp/cadre-p3at-test-" + std::to_string(::getpid());
  auto server = sim_world::SimServer::create(world, sim_world::ServerConfig{.run_dir = run_dir, .base_port = port});
  ASSERT_TRUE(server) << server.error().message;
  int quit_pipe[2];
  ASSERT_EQ(::pipe(quit_pipe), 0);
  std::FILE* sink = std::fopen("/dev/null", "w");
  std::thread loop([&] {
    static const volatile std::sig_atomic_t never = 0;
    (void)(*server)->run(quit_pipe[0], sink, never, [] { return std::chrono::steady_clock::now(); });
  });
  struct Quit {   // however the test ends: "quit" on the server's stdin, join, clean up
    int (&fds)[2];
    std::thread& t;
    std::FILE* out;
    std::string dir;
    ~Quit() {
      EXPECT_EQ(::write(fds[1], "quit\n", 5), 5);
      t.join();
      ::close(fds[0]);
      ::close(fds[1]);
      std::fclose(out);
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } quit{quit_pipe, loop, sink, run_dir};
  auto link = arcos::open_transport("127.0.0.1:" + std::to_string(port));
  ASSERT_TRUE(link) << link.error().message;
  arcos::StreamDecoder dec;
  const auto send = [&](const std::vector<std::uint8_t>& f) { EXPECT_TRUE((*link)->write(f)); };
  for (std::uint8_t n : {arcos::kSync0, arcos::kSync1, arcos::kSync2}) send(arcos::encode_command_raw(n));
  send(cmd(Command::kOpen));
  auto last_pulse = std::chrono::steady_clock::now();
  // Arrival times of the next `count` SIPs (this thread's clock: the machine's load adds jitter).
  const auto sips = [&](std::size_t count) {
    std::vector<std::chrono::steady_clock::time_point> when;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (when.size() < count && std::chrono::steady_clock::now() < deadline) {
      std::array<std::uint8_t, 512> buf{};
      auto n = (*link)->read(buf, arcos::Millis{5});
      if (!n) break;
      dec.feed(std::span(buf).first(*n));
      while (auto r = dec.next()) {
        if (*r && is_sip(**r)) when.push_back(std::chrono::steady_clock::now());
      }
      if (std::chrono::steady_clock::now() - last_pulse > 200ms) {
        send(cmd(Command::kPulse));
        last_pulse = std::chrono::steady_clock::now();
      }
    }
    return when;
  };
  (void)sips(2);   // the first may follow OPEN closely
  // Quantised to the 20 ms tick, many gaps are 80 or 120 ms; steady, they are 100 +- 1 ms. A
  // window of 20 gaps passes with at most 2 outside 100 +- 8 ms; up to 3 windows, as a busy
  // machine may delay this thread now and then.
  int best = 1000;
  double best_mean = 0.0;
  for (int window = 0; window < 3 && best > 2; ++window) {
    const auto when = sips(21);
    ASSERT_EQ(when.size(), 21u);
    int off = 0;
    for (std::size_t i = 1; i < when.size(); ++i) {
      const auto gap = std::chrono::duration_cast<std::chrono::milliseconds>(when[i] - when[i - 1]);
      if (gap < 92ms || gap > 108ms) ++off;
    }
    if (off < best) {
      best = off;
      best_mean = std::chrono::duration<double, std::milli>(when.back() - when.front()).count() / 20.0;
    }
  }
  EXPECT_LE(best, 2) << "SIP gaps outside 100 +- 8 ms in every window";
  EXPECT_NEAR(best_mean, 100.0, 2.0);
}

// --- safety ----------------------------------------------------------------------------------------

TEST(P3atEmulatorSafety, ATcpDisconnectEndsTheSessionAndStopsTheMotors) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kVel, 300));
  rig.run_for(500ms);
  ASSERT_EQ(rig.robot_.velocity(), 300.0);
  rig.unplug();   // the client crashed
  rig.run_for(20ms, false);
  EXPECT_FALSE(rig.robot_.is_open());
  EXPECT_FALSE(rig.robot_.motors_enabled());
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  EXPECT_EQ(rig.robot_.sessions_ended_by_link(), 1);
  const double x = rig.robot_.pose().x();
  // The next client's SYNC0 is answered as a SYNC (echo 0), not taken as a PULSE of the old
  // session: it must SYNC again, and the robot stays where it is until it ENABLEs and commands.
  rig.plug();
  rig.client_->send(arcos::encode_command_raw(arcos::kSync0));
  rig.run_for(20ms, false);
  ASSERT_FALSE(rig.others_.empty());
  EXPECT_EQ(rig.others_.back().type, arcos::kSync0);
  EXPECT_TRUE(rig.sips_.empty() || !rig.robot_.is_open());
  ASSERT_TRUE(rig.open(/*enable=*/false));
  rig.run_for(3s);
  EXPECT_EQ(rig.robot_.pose().x(), x);
  EXPECT_EQ(rig.robot_.sessions_opened(), 2);
}

TEST(P3atEmulatorSafety, ANewNetworkClientReplacingTheOldOneEndsItsSession) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kVel, 300));
  rig.run_for(200ms);
  auto old_client = std::move(rig.client_);   // still connected, but replaced
  rig.plug();
  EXPECT_FALSE(rig.robot_.is_open());
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  old_client->send(cmd(Command::kVel, 300));   // goes to the old socket, which nobody reads
  rig.run_for(200ms, false);
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
}

TEST(P3atEmulatorSafety, OnASerialLinkAHangUpLeavesTheControllerOpen) {
  Rig rig({}, LinkKind::kSerial);
  ASSERT_TRUE(rig.open());
  rig.unplug();
  rig.run_for(20ms, false);
  EXPECT_TRUE(rig.robot_.is_open());   // a cable: the controller does not know
  EXPECT_FALSE(rig.robot_.attached());
}

TEST(P3atEmulatorSafety, CommandsSentDuringACutAreLostNotReplayed) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.robot_.set_link_cut(true);
  const auto vels = rig.robot_.commands_received(static_cast<std::uint8_t>(Command::kVel));
  rig.client_->send(cmd(Command::kVel, 400));   // read and dropped at the next step
  rig.run_for(100ms, false);
  rig.client_->send(cmd(Command::kMove, 2000));   // still in the kernel buffer at the uncut
  rig.client_->send(cmd(Command::kRVel, 30));
  rig.robot_.set_link_cut(false);
  const Eigen::Vector3d pose = rig.robot_.pose();
  rig.run_for(1s);
  EXPECT_EQ(rig.robot_.commands_received(static_cast<std::uint8_t>(Command::kVel)), vels);
  EXPECT_EQ(rig.robot_.commands_received(static_cast<std::uint8_t>(Command::kMove)), 0);
  EXPECT_FALSE(rig.robot_.move_pending());
  EXPECT_EQ(rig.robot_.pose(), pose);
  EXPECT_GE(rig.robot_.bytes_lost(), 3u * 9u);
  EXPECT_TRUE(rig.robot_.is_open());   // what follows the uncut is read as usual
  rig.client_->send(cmd(Command::kVel, 100));
  rig.run_for(100ms);
  EXPECT_EQ(rig.robot_.velocity(), 100.0);
}

TEST(P3atEmulatorSafety, CloseClosesTheTcpLinkAndStopsTheRobot) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kMove, 3000));
  rig.run_for(500ms);
  ASSERT_GT(rig.robot_.velocity(), 0.0);
  rig.client_->send(cmd(Command::kClose));
  rig.client_->send(cmd(Command::kPulse));   // after CLOSE: never read
  rig.run_for(50ms, false);
  EXPECT_FALSE(rig.robot_.is_open());
  EXPECT_FALSE(rig.robot_.attached());
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  EXPECT_FALSE(rig.robot_.move_pending());
  EXPECT_TRUE(rig.client_->eof());
  // Over a serial link CLOSE ends the session but the cable stays.
  Rig serial({}, LinkKind::kSerial);
  ASSERT_TRUE(serial.open());
  serial.client_->send(cmd(Command::kClose));
  serial.run_for(50ms, false);
  EXPECT_FALSE(serial.robot_.is_open());
  EXPECT_TRUE(serial.robot_.attached());
}

TEST(P3atEmulatorSafety, TheWatchdogStopsAMoveAndATurnWithoutKeepAlive) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  rig.client_->send(cmd(Command::kMove, 10000));
  rig.client_->send(cmd(Command::kDHead, 170));
  rig.run_for(1900ms, false);
  EXPECT_TRUE(rig.robot_.move_pending());
  EXPECT_EQ(rig.robot_.watchdog_trips(), 0);
  rig.run_for(300ms, false);   // 2 s without a command
  EXPECT_EQ(rig.robot_.watchdog_trips(), 1);
  EXPECT_FALSE(rig.robot_.move_pending());
  EXPECT_FALSE(rig.robot_.heading_pending());
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  const Eigen::Vector3d pose = rig.robot_.pose();
  rig.run_for(1s, false);
  EXPECT_EQ(rig.robot_.pose(), pose);
}

// Through cadre-sim's TCP seam (SimServer, driven step by step from this thread): a client that
// drives and then drops its connection leaves the robot closed and stopped.
TEST(P3atEmulatorSafety, CadreSimEndsTheSessionWhenTheTcpClientGoes) {
  auto spec = sim_world::parse_world(
      "world: drop\narea: [[0, 0], [10, 0], [10, 10], [0, 10]]\nsafe_zone: [[8, 0], [10, 0], [10, 2], [8, 2]]\n"
      "robots:\n  - {id: r1, start: [5, 5, 0], devices: [base]}\n",
      "");
  ASSERT_TRUE(spec) << spec.error().message;
  sim_world::World world(std::move(*spec), std::chrono::steady_clock::now());
  const int port = 31000 + static_cast<int>(::getpid() % 2000);
  const std::string run_dir = "/tmp/cadre-p3at-drop-" + std::to_string(::getpid());
  auto server = sim_world::SimServer::create(world, sim_world::ServerConfig{.run_dir = run_dir, .base_port = port});
  ASSERT_TRUE(server) << server.error().message;
  const auto pump = [&](std::chrono::milliseconds d) {
    const auto end = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < end) {
      (*server)->poll_io(5ms);
      (*server)->tick(std::chrono::steady_clock::now());
    }
  };
  {
    auto link = arcos::open_transport("127.0.0.1:" + std::to_string(port));
    ASSERT_TRUE(link) << link.error().message;
    for (const auto& f : {arcos::encode_command_raw(arcos::kSync0), arcos::encode_command_raw(arcos::kSync1),
                          arcos::encode_command_raw(arcos::kSync2), cmd(Command::kOpen), cmd(Command::kEnable, 1),
                          cmd(Command::kVel, 300)}) {
      ASSERT_TRUE((*link)->write(f));
      pump(30ms);
    }
    pump(200ms);
    ASSERT_TRUE(world.base(0)->is_open());
    EXPECT_EQ(world.base(0)->velocity(), 300.0);
  }   // the client goes away without CLOSE
  pump(100ms);
  EXPECT_FALSE(world.base(0)->is_open());
  EXPECT_FALSE(world.base(0)->motors_enabled());
  EXPECT_EQ(world.base(0)->velocity(), 0.0);
  EXPECT_EQ(world.base(0)->sessions_ended_by_link(), 1);
  EXPECT_NE(world.status_json().find("\"open\":false"), std::string::npos);
  const double x = world.true_pose(0).x();
  pump(300ms);
  EXPECT_EQ(world.true_pose(0).x(), x);
  server->reset();
  std::error_code ec;
  std::filesystem::remove_all(run_dir, ec);
}

TEST(P3atEmulatorSafety, AKilledRobotLosesItsSessionAndARevivedOneMustBeSyncedAgain) {
  auto spec = sim_world::parse_world(
      "world: kill\narea: [[0, 0], [10, 0], [10, 10], [0, 10]]\nsafe_zone: [[8, 0], [10, 0], [10, 2], [8, 2]]\n"
      "robots:\n  - {id: r1, start: [5, 5, 0], devices: [base]}\n",
      "");
  ASSERT_TRUE(spec) << spec.error().message;
  sim_world::World world(std::move(*spec), kT0);
  auto pair = arcos::make_socketpair();
  ASSERT_TRUE(pair);
  world.attach_base(0, std::move(pair->a));
  RawClient client(std::move(pair->b));
  TimePoint t = kT0;
  std::vector<Packet> got;
  const auto run = [&](std::chrono::milliseconds d) {
    for (const TimePoint end = t + d; t < end;) {
      t += 10ms;
      world.step(t);
      for (auto& p : client.read()) got.push_back(p);
    }
  };
  for (const auto& f : {arcos::encode_command_raw(arcos::kSync0), arcos::encode_command_raw(arcos::kSync1),
                        arcos::encode_command_raw(arcos::kSync2), cmd(Command::kOpen), cmd(Command::kEnable, 1),
                        cmd(Command::kVel, 300)}) {
    client.send(f);
    run(20ms);
  }
  ASSERT_TRUE(world.base(0)->is_open());
  EXPECT_EQ(world.command("kill r1"), "ok kill r1");
  EXPECT_FALSE(world.base(0)->is_open());
  EXPECT_EQ(world.base(0)->velocity(), 0.0);
  run(500ms);
  EXPECT_EQ(world.command("revive r1"), "ok revive r1");
  got.clear();
  client.send(cmd(Command::kPulse));   // the old session's keep-alive: a SYNC0 to a closed controller
  client.send(cmd(Command::kVel, 300));
  run(500ms);
  EXPECT_FALSE(world.base(0)->is_open());
  EXPECT_TRUE(std::none_of(got.begin(), got.end(), is_sip));
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front().type, arcos::kSync0);   // answered as a SYNC0
  EXPECT_EQ(world.base(0)->velocity(), 0.0);
}

// --- cadre-bridge's BaseDriver against the same rules ------------------------------------------------

class DriverRig {
 public:
  explicit DriverRig(LinkKind kind = LinkKind::kNetwork) : robot_(EmulatorConfig{}, kT0), kind_(kind) { make_driver(); }
  void make_driver() {
    base_ = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [this]() -> Result<std::unique_ptr<arcos::Transport>> {
      auto pair = arcos::make_socketpair();
      if (!pair) return std::unexpected(pair.error());
      robot_.attach(std::move(pair->a), kind_);
      return std::unique_ptr<arcos::Transport>(std::make_unique<arcos::FdTransport>(std::move(pair->b), "socketpair"));
    });
  }
  void run_for(std::chrono::milliseconds d, const std::function<void()>& each = {}) {
    const TimePoint end = t_ + d;
    while (t_ < end) {
      t_ += 10ms;
      if (each) each();
      robot_.step(t_);
      if (base_) {
        base_->step(t_);
        for (auto& e : base_->take_events()) events_.push_back(e);
      }
    }
  }
  bool connect() {
    (void)base_->connect(t_);
    for (int i = 0; i < 1000; ++i) {
      run_for(10ms);
      if (base_->state().connected && base_->state().sips > 0) return true;
    }
    return false;
  }
  [[nodiscard]] bool event(const std::string& what) const {
    return std::any_of(events_.begin(), events_.end(), [&](const std::string& e) { return e.find(what) != std::string::npos; });
  }
  P3atEmulator robot_;
  LinkKind kind_;
  std::unique_ptr<arcos::BaseDriver> base_;
  TimePoint t_ = kT0;
  std::vector<std::string> events_;
};

TEST(P3atEmulatorWithBaseDriver, ACrashedDriverStopsTheRobotAndTheNextSyncsAfresh) {
  DriverRig rig;
  ASSERT_TRUE(rig.connect());
  EXPECT_TRUE(rig.robot_.sonar_enabled());
  rig.run_for(1s, [&] { rig.base_->set_velocity(0.4, 0.0, rig.t_); });
  ASSERT_EQ(rig.robot_.velocity(), 400.0);
  rig.base_.reset();   // the process died: its socket closed without CLOSE
  rig.run_for(20ms);
  EXPECT_FALSE(rig.robot_.is_open());
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  const double x = rig.robot_.pose().x();
  rig.make_driver();
  rig.events_.clear();
  ASSERT_TRUE(rig.connect());
  EXPECT_FALSE(rig.event("still open"));
  EXPECT_EQ(rig.base_->connection().stale_closes(), 0);
  EXPECT_EQ(rig.robot_.sessions_opened(), 2);
  EXPECT_NEAR(rig.robot_.pose().x(), x, 1e-9);   // no motion until the new driver commands it
  rig.run_for(1s, [&] { rig.base_->set_velocity(0.2, 0.0, rig.t_); });
  EXPECT_EQ(rig.robot_.velocity(), 200.0);
}

TEST(P3atEmulatorWithBaseDriver, AfterACutTheRobotStaysStoppedUntilTheDriverCommandsAgain) {
  DriverRig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(500ms, [&] { rig.base_->set_velocity(0.3, 0.0, rig.t_); });
  rig.robot_.set_link_cut(true);
  // The driver keeps commanding into the cut link until it gives it up.
  rig.run_for(4s, [&] { rig.base_->set_velocity(0.3, 0.0, rig.t_); });
  EXPECT_FALSE(rig.base_->state().connected);
  EXPECT_EQ(rig.robot_.velocity(), 0.0);   // the watchdog, or the driver's new connection
  const Eigen::Vector3d pose = rig.robot_.pose();
  rig.base_->clear_command(rig.t_);
  rig.robot_.set_link_cut(false);
  ASSERT_TRUE(rig.connect());
  rig.run_for(1s);
  EXPECT_EQ(rig.robot_.pose(), pose);   // nothing replayed
  EXPECT_GT(rig.robot_.bytes_lost(), 0u);
  rig.run_for(1s, [&] { rig.base_->set_velocity(0.1, 0.0, rig.t_); });
  EXPECT_GT(rig.robot_.pose().x(), pose.x() + 50.0);
}

TEST(P3atEmulatorWithBaseDriver, DisconnectClosesTheSessionAndStopsTheRobot) {
  DriverRig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(500ms, [&] { rig.base_->set_velocity(0.3, 0.2, rig.t_); });
  rig.base_->disconnect();
  rig.run_for(20ms);
  EXPECT_FALSE(rig.robot_.is_open());
  EXPECT_FALSE(rig.robot_.attached());
  EXPECT_EQ(rig.robot_.velocity(), 0.0);
  EXPECT_EQ(rig.robot_.rot_velocity(), 0.0);
}

}  // namespace
}  // namespace cadre::p3at_emulator
