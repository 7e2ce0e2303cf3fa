// The ARCOS connection state machine and BaseDriver against the P3-AT emulator, over a
// socketpair, a pty and TCP loopback. Simulated time only: each test steps both sides with an
// injected clock (10 ms ticks); no assertion depends on how fast this machine is.
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/arcos/commands.hpp"
#include "cadre/arcos/connection.hpp"
#include "cadre/p3at_emulator/emulator.hpp"
#include "cadre/p3at_emulator/pty.hpp"

namespace cadre::arcos {
namespace {

using namespace std::chrono_literals;
using p3at_emulator::EmulatorConfig;
using p3at_emulator::P3atEmulator;

using Frames = std::vector<std::vector<std::uint8_t>>;
const TimePoint kT0 = TimePoint{} + std::chrono::hours(1);

bool any_contains(const std::vector<std::string>& lines, const std::string& what) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(what) != std::string::npos; });
}

// --- Connection alone: the bytes of each step ------------------------------------------------

Packet reply(std::uint8_t type) { return Packet{type, {}}; }

TEST(ArcosConnection, HandshakeSendsSync012ThenOpenPulseConfigThenEnables) {
  Connection c(ConnectionConfig{});
  c.start(kT0);
  EXPECT_EQ(c.take_output(), Frames{encode_command(Command::kPulse)});   // SYNC0
  c.on_packet(reply(0), kT0);
  EXPECT_EQ(c.take_output(), Frames{encode_command(Command::kOpen)});    // SYNC1
  c.on_packet(reply(1), kT0);
  EXPECT_EQ(c.take_output(), Frames{encode_command(Command::kClose)});   // SYNC2
  c.on_packet(encode_sync2_reply({"AMRISim", "Pioneer", "p3at"}), kT0);
  EXPECT_EQ(c.state(), LinkState::kOpening);
  EXPECT_EQ(c.take_output(), (Frames{encode_command(Command::kOpen), encode_command(Command::kPulse),
                                          *encode_command_int(Command::kConfig, 0)}));
  EXPECT_DOUBLE_EQ(c.params()->dist_conv, 0.465);
  c.on_packet(*encode_config(RobotConfig{}), kT0 + 50ms);
  EXPECT_EQ(c.state(), LinkState::kConnected);
  const auto out = c.take_output();
  // stop before enabling: VEL 0, RVEL 0, SONAR 1, ENABLE 1
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0], *encode_command_int(Command::kVel, 0));
  EXPECT_EQ(out[3], *encode_command_int(Command::kEnable, 1));
}

TEST(ArcosConnection, ASipDuringSyncMeansStillOpenCloseThenRestart) {
  Connection c(ConnectionConfig{});
  c.start(kT0);
  (void)c.take_output();
  c.on_packet(*encode_sip(StandardSip{}), kT0 + 10ms);
  EXPECT_EQ(c.state(), LinkState::kClosingStale);
  EXPECT_EQ(c.take_output(), Frames{encode_command(Command::kClose)});
  c.on_packet(*encode_sip(StandardSip{}), kT0 + 100ms);   // still draining: ignored
  EXPECT_TRUE(c.take_output().empty());
  c.on_tick(kT0 + 600ms);
  EXPECT_EQ(c.state(), LinkState::kSync0);
  EXPECT_EQ(c.take_output(), Frames{encode_command(Command::kPulse)});
  EXPECT_EQ(c.stale_closes(), 1);
}

TEST(ArcosConnection, AnOutOfSequenceReplyRestartsAtSync0) {
  Connection c(ConnectionConfig{});
  c.start(kT0);
  c.on_packet(reply(0), kT0);
  (void)c.take_output();
  c.on_packet(reply(2), kT0);   // expected 1
  EXPECT_EQ(c.state(), LinkState::kSync0);
  EXPECT_EQ(c.take_output(), Frames{encode_command(Command::kPulse)});
}

TEST(ArcosConnection, SilenceFailsAfterMaxAttemptsWithAClearError) {
  ConnectionConfig cfg;
  cfg.max_attempts = 3;
  Connection c(cfg);
  c.start(kT0);
  TimePoint t = kT0;
  for (int i = 0; i < 10 && c.state() != LinkState::kFailed; ++i) c.on_tick(t += 600ms);
  ASSERT_EQ(c.state(), LinkState::kFailed);
  EXPECT_NE(c.failure()->message.find("after 3 attempts"), std::string::npos) << c.failure()->message;
  EXPECT_EQ(c.silent_tries(), 4);
}

TEST(ArcosConnection, AnUnknownSubtypeFailsNamingIt) {
  Connection c(ConnectionConfig{});
  c.start(kT0);
  c.on_packet(reply(0), kT0);
  c.on_packet(reply(1), kT0);
  c.on_packet(encode_sync2_reply({"MobileSim", "Pioneer", "box"}), kT0);
  ASSERT_EQ(c.state(), LinkState::kFailed);
  EXPECT_EQ(c.failure()->code, ErrorCode::kNotFound);
  EXPECT_NE(c.failure()->message.find("'box'"), std::string::npos);
}

TEST(ArcosConnection, NoConfigReplyIsToleratedOnceSipsFlow) {
  Connection c(ConnectionConfig{});
  c.start(kT0);
  c.on_packet(reply(0), kT0);
  c.on_packet(reply(1), kT0);
  c.on_packet(encode_sync2_reply({"r", "Pioneer", "p3at-sh"}), kT0);
  c.on_packet(*encode_sip(StandardSip{}), kT0 + 100ms);
  c.on_tick(kT0 + 1100ms);
  EXPECT_EQ(c.state(), LinkState::kConnected);
  EXPECT_FALSE(c.config());
}

// --- BaseDriver against the emulator ---------------------------------------------------------

// Both sides in one thread. Over a socketpair a write is readable at once; over a pty the
// kernel may deliver a little later, so after each tick the rig polls the pty for up to 1 ms
// of real time and steps again at the same simulated time while bytes are in flight.
class Rig {
 public:
  explicit Rig(EmulatorConfig robot_cfg = {}, DriverConfig cfg = {}, bool use_pty = false)
      : robot_(robot_cfg, kT0), use_pty_(use_pty) {
    if (use_pty_) {
      auto pty = p3at_emulator::open_pty_pair();
      EXPECT_TRUE(pty) << pty.error().message;
      pty_ = std::move(*pty);
      robot_.attach(std::move(pty_.master));
      master_fd_ = -1;
    }
    base_ = std::make_unique<BaseDriver>(cfg, [this]() -> Result<std::unique_ptr<Transport>> {
      ++opens_;
      if (use_pty_) return open_transport(pty_.slave_path);
      auto pair = make_socketpair();
      if (!pair) return std::unexpected(pair.error());
      robot_.attach(std::move(pair->a));
      return std::unique_ptr<Transport>(std::make_unique<FdTransport>(std::move(pair->b), "socketpair"));
    });
  }

  void run_for(std::chrono::milliseconds d, const std::function<void()>& each_tick = {}) {
    const TimePoint end = t_ + d;
    while (t_ < end) {
      t_ += 10ms;
      if (each_tick) each_tick();
      robot_.step(t_);
      base_->step(t_);
      if (use_pty_) settle();
      auto ev = base_->take_events();
      events_.insert(events_.end(), ev.begin(), ev.end());
    }
  }
  bool run_until(std::chrono::milliseconds limit, const std::function<bool()>& done) {
    const TimePoint end = t_ + limit;
    while (t_ < end) {
      run_for(10ms);
      if (done()) return true;
    }
    return false;
  }
  bool connect() {
    (void)base_->connect(t_);
    return run_until(10s, [&] { return base_->state().connected && base_->state().sips > 0; });
  }

  P3atEmulator& robot() { return robot_; }
  BaseDriver& base() { return *base_; }
  TimePoint now() const { return t_; }
  const std::vector<std::string>& events() const { return events_; }
  int opens() const { return opens_; }

 private:
  void settle() {
    pollfd p{pty_.slave_keepalive.get(), POLLIN, 0};
    for (int i = 0; i < 10 && ::poll(&p, 1, 1) > 0; ++i) {
      robot_.step(t_);
      base_->step(t_);
    }
    // the master side: commands the driver wrote
    robot_.step(t_);
    base_->step(t_);
  }

  P3atEmulator robot_;
  bool use_pty_;
  p3at_emulator::PtyPair pty_;
  int master_fd_ = -1;
  std::unique_ptr<BaseDriver> base_;
  TimePoint t_ = kT0;
  std::vector<std::string> events_;
  int opens_ = 0;
};

TEST(ArcosDriver, ConnectsOverASocketpairAndReportsTheRobot) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto& s = rig.base().state();
  EXPECT_EQ(s.identity->name, "cadre-p3at");
  EXPECT_EQ(s.identity->robot_class, "Pioneer");
  EXPECT_EQ(s.identity->subtype, "p3at-sh");
  rig.run_for(1s);
  EXPECT_GE(s.sips, 5u);
  EXPECT_TRUE(s.motors_enabled);
  EXPECT_TRUE(rig.robot().motors_enabled());
  EXPECT_NEAR(s.battery_v, 13.0, 1e-9);
  EXPECT_FALSE(s.estop);
  EXPECT_EQ(rig.robot().commands_received(static_cast<std::uint8_t>(Command::kConfig)), 1);
}

TEST(ArcosDriver, OdometryFollowsCommandedVelocityForSimulatedTime) {
  EmulatorConfig rc;
  rc.identity.subtype = "p3at";   // 0.465 mm per unit: the factor must be applied
  Rig rig(rc);
  ASSERT_TRUE(rig.connect());
  const Eigen::Vector3d start = rig.base().state().pose;
  rig.run_for(5s, [&] { rig.base().set_velocity(0.3, 0.0, rig.now()); });   // 300 mm/s for 5 s
  rig.run_for(300ms, [&] { rig.base().set_velocity(0.0, 0.0, rig.now()); });
  const auto& s = rig.base().state();
  EXPECT_NEAR(s.pose.x() - start.x(), 1.5, 0.05);
  EXPECT_NEAR(s.pose.y() - start.y(), 0.0, 0.01);
  EXPECT_NEAR(rig.robot().pose().x() / 1000.0, s.pose.x() - start.x(), 0.01);
  rig.run_for(2s, [&] { rig.base().set_velocity(0.0, 0.5, rig.now()); });   // ~28.6 deg/s
  rig.run_for(300ms, [&] { rig.base().set_velocity(0.0, 0.0, rig.now()); });
  // RVEL is whole deg/s: 29 deg/s for 2 s
  EXPECT_NEAR(normalize_angle(s.pose.z() - start.z()), 2.0 * 29.0 * std::numbers::pi / 180.0, 0.06);
}

TEST(ArcosDriver, MeasuredVelocityComesFromTheSip) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(1s, [&] { rig.base().set_velocity(0.2, 0.1, rig.now()); });
  EXPECT_NEAR(rig.base().state().velocity.x(), 0.2, 0.002);
  EXPECT_NEAR(rig.base().state().velocity.y(), 6.0 * std::numbers::pi / 180.0, 0.01);   // RVEL 6 deg/s
}

TEST(ArcosDriver, EStopIsReportedStopsTheRobotAndMotorsComeBackAfterRelease) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(500ms, [&] { rig.base().set_velocity(0.3, 0.0, rig.now()); });
  rig.robot().set_estop(true);
  rig.run_for(500ms, [&] { rig.base().set_velocity(0.3, 0.0, rig.now()); });
  EXPECT_TRUE(rig.base().state().estop);
  EXPECT_FALSE(rig.base().state().motors_enabled);
  EXPECT_TRUE(rig.base().state().commanding_stop);
  EXPECT_EQ(rig.robot().commanded_v(), 0.0);
  rig.robot().set_estop(false);
  EXPECT_TRUE(rig.run_until(3s, [&] { return rig.base().state().motors_enabled; }));
  EXPECT_FALSE(rig.base().state().estop);
}

TEST(ArcosDriver, ARobotStillOpenFromAnEarlierClientIsClosedAndResynced) {
  EmulatorConfig rc;
  rc.start_open = true;
  Rig rig(rc);
  ASSERT_TRUE(rig.connect());
  EXPECT_EQ(rig.base().connection().stale_closes(), 1);
  EXPECT_TRUE(any_contains(rig.events(), "still open"));
  EXPECT_EQ(rig.robot().sessions_opened(), 2);
}

TEST(ArcosDriver, ACutLinkIsDetectedAndReconnectedWithBackoff) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.robot().set_link_cut(true);
  EXPECT_TRUE(rig.run_until(5s, [&] { return !rig.base().state().connected; }));
  EXPECT_EQ(rig.base().state().links_lost, 1u);
  EXPECT_NE(rig.base().state().last_error.find("no packet for"), std::string::npos) << rig.base().state().last_error;
  rig.run_for(10s);   // still cut: handshakes fail, reopened with growing backoff
  EXPECT_GE(rig.opens(), 2);
  rig.robot().set_link_cut(false);
  EXPECT_TRUE(rig.run_until(30s, [&] { return rig.base().state().connected; }));
  EXPECT_EQ(rig.base().state().connects, 2u);
  // The controller stayed open through the cut, so the new handshake had to close it first.
  EXPECT_TRUE(any_contains(rig.events(), "still open"));
}

TEST(ArcosDriver, KeepAliveNeverLeavesTheRobotMoreThan500msWithoutACommand) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(10s);   // no motion commands at all
  EXPECT_LE(rig.robot().longest_command_gap(), 500ms);
  EXPECT_EQ(rig.robot().watchdog_trips(), 0);
}

TEST(ArcosDriver, AStaleCommandStopsTheRobot) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.base().set_velocity(0.4, 0.0, rig.now());   // once, never refreshed
  rig.run_for(300ms);
  EXPECT_EQ(rig.robot().commanded_v(), 400.0);
  EXPECT_FALSE(rig.base().state().commanding_stop);
  rig.run_for(1s);   // older than command_max_age (600 ms)
  EXPECT_EQ(rig.robot().commanded_v(), 0.0);
  EXPECT_TRUE(rig.base().state().commanding_stop);
}

TEST(ArcosDriver, NoValidAssignmentStopsTheRobotAtOnce) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(300ms, [&] { rig.base().set_velocity(0.4, 0.2, rig.now()); });
  EXPECT_GT(rig.robot().commanded_v(), 0.0);
  rig.base().clear_command(rig.now());
  rig.run_for(20ms);
  EXPECT_EQ(rig.robot().commanded_v(), 0.0);
  EXPECT_EQ(rig.robot().commanded_w(), 0.0);
}

TEST(ArcosDriver, VelocityIsClampedToTheRobotMaximum) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.run_for(200ms, [&] { rig.base().set_velocity(5.0, -20.0, rig.now()); });
  EXPECT_EQ(rig.robot().commanded_v(), 1200.0);
  EXPECT_NEAR(rig.robot().commanded_w(), -300.0 * std::numbers::pi / 180.0, 1e-9);
}

TEST(ArcosDriver, SonarStallAndBatteryReachTheState) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.robot().set_sonar_range(3, 1234);
  rig.robot().set_stall(true, false);
  rig.run_for(1s);
  const auto& s = rig.base().state();
  ASSERT_GE(s.sonar.size(), 16u);
  ASSERT_TRUE(s.sonar[3]);
  EXPECT_DOUBLE_EQ(s.sonar[3]->range_m, 1.234);
  ASSERT_TRUE(s.sonar[4]);
  EXPECT_DOUBLE_EQ(s.sonar[4]->range_m, 5.0);
  EXPECT_TRUE(s.left_stalled);
  EXPECT_FALSE(s.right_stalled);
}

TEST(ArcosDriver, AnUnknownSubtypeIsReportedAndRetried) {
  EmulatorConfig rc;
  rc.identity.subtype = "box";
  Rig rig(rc);
  (void)rig.base().connect(rig.now());
  rig.run_for(3s);
  EXPECT_FALSE(rig.base().state().connected);
  EXPECT_NE(rig.base().state().last_error.find("no parameters for robot subtype 'box'"), std::string::npos)
      << rig.base().state().last_error;
  EXPECT_GE(rig.opens(), 2);
}

TEST(ArcosDriver, AnOpenFailureIsRetriedWithBackoff) {
  int calls = 0;
  BaseDriver base(DriverConfig{}, [&]() -> Result<std::unique_ptr<Transport>> {
    ++calls;
    return fail(ErrorCode::kIo, "open /dev/nothing: No such file");
  });
  TimePoint t = kT0;
  EXPECT_FALSE(base.connect(t));
  // backoff 500, 1000, 2000, 4000 ms: by t0 + 7.6 s five opens in all
  for (int i = 0; i < 760; ++i) base.step(t += 10ms);
  EXPECT_EQ(calls, 5);
  EXPECT_NE(base.state().last_error.find("/dev/nothing"), std::string::npos);
}

// --- the same over a pseudo-terminal (the driver's serial transport, unchanged) ----------------

TEST(ArcosDriverPty, ConnectsReceivesSipsAndIntegratesOdometry) {
  Rig rig({}, {}, /*use_pty=*/true);
  ASSERT_TRUE(rig.connect());
  EXPECT_EQ(rig.base().state().identity->subtype, "p3at-sh");
  const Eigen::Vector3d start = rig.base().state().pose;
  rig.run_for(2s, [&] { rig.base().set_velocity(0.25, 0.0, rig.now()); });
  rig.run_for(300ms, [&] { rig.base().set_velocity(0.0, 0.0, rig.now()); });
  EXPECT_NEAR(rig.base().state().pose.x() - start.x(), 0.5, 0.05);
  EXPECT_EQ(rig.base().state().decoder.bad_checksum, 0u);
}

TEST(ArcosDriverPty, ACutLinkIsDetectedAndTheDeviceReopened) {
  Rig rig({}, {}, /*use_pty=*/true);
  ASSERT_TRUE(rig.connect());
  rig.robot().set_link_cut(true);
  EXPECT_TRUE(rig.run_until(5s, [&] { return !rig.base().state().connected; }));
  rig.run_for(1s);
  rig.robot().set_link_cut(false);
  EXPECT_TRUE(rig.run_until(30s, [&] { return rig.base().state().connected; }));
  EXPECT_EQ(rig.base().state().connects, 2u);
  EXPECT_GE(rig.opens(), 2);
}

TEST(ArcosDriverPty, SilenceOnASerialPortWalksTheBaudFallback) {
  Rig rig({}, {}, /*use_pty=*/true);
  rig.robot().set_link_cut(true);
  (void)rig.base().connect(rig.now());
  rig.run_for(3s);   // 3 silent SYNC0 tries at 500 ms each
  EXPECT_TRUE(any_contains(rig.events(), "trying 38400 baud"));
}

// --- TCP (as to MobileSim / AMRISim on 8101), on loopback with a kernel-chosen port -------------

TEST(ArcosDriverTcp, ConnectsToAnEmulatorBehindALoopbackSocket) {
  UniqueFd listener(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  ASSERT_TRUE(listener.valid());
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(listener.get(), 1), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(listener.get(), reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string spec = "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));

  P3atEmulator robot(EmulatorConfig{}, kT0);
  BaseDriver base(DriverConfig{}, [&]() -> Result<std::unique_ptr<Transport>> {
    auto t = open_transport(spec);
    if (t) robot.attach(UniqueFd(::accept4(listener.get(), nullptr, nullptr, SOCK_CLOEXEC)));   // backlog: immediate
    return t;
  });
  TimePoint t = kT0;
  ASSERT_TRUE(base.connect(t));
  for (int i = 0; i < 1000 && !(base.state().connected && base.state().sips > 2); ++i) {
    t += 10ms;
    robot.step(t);
    base.step(t);
    pollfd p[1] = {{listener.get(), 0, 0}};
    (void)::poll(p, 1, 1);   // let loopback deliver
  }
  EXPECT_TRUE(base.state().connected);
  EXPECT_GT(base.state().sips, 2u);
}

TEST(ArcosTransport, TcpSpecWithoutAPortIsRejected) {
  auto t = open_tcp("localhost:");
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().code, ErrorCode::kInvalidInput);
}

TEST(ArcosTransport, AMissingSerialDeviceIsAnIoErrorNamingIt) {
  auto t = open_transport("/dev/cadre-no-such-tty");
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().code, ErrorCode::kIo);
  EXPECT_NE(t.error().message.find("/dev/cadre-no-such-tty"), std::string::npos);
}

}  // namespace
}  // namespace cadre::arcos
