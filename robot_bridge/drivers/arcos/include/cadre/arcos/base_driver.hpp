// BaseDriver: one Pioneer P3-AT base over ARCOS, stepped from outside with an injected clock.
// It owns the transport (through a factory, so it can reopen it), the streaming decoder, the
// handshake (Connection), odometry and the command watchdog; a bridge calls it from its loop.
//
//   BaseDriver base(DriverConfig{}, [] { return open_transport("/dev/ttyS0"); });
//   base.connect(now);
//   loop: base.set_velocity(0.3, 0.0, now);   // when a fresh command arrives (m/s, rad/s)
//         base.step(now);                     // every 10-100 ms
//         const BaseState& s = base.state();  // pose (m, m, rad), sonar, bumpers, stall, E-stop
//
// Watchdog rule: while connected the base gets a motion command (VEL + RVEL) at least every
// `refresh_period` (default 300 ms, under ARIA's 500 ms and the firmware's ~2 s watchdog; notes
// §1.5). The command sent is the last set_velocity() if it is younger than `command_max_age`
// (default 600 ms, RosAria's cmd_vel_timeout); with no command, after clear_command() (no valid
// assignment), with a stale command or while the E-stop is pressed it is VEL 0 / RVEL 0.
// Link loss: a read/write error, `link_timeout` (default 2 s) without any packet while connected,
// or a failed handshake closes the transport; it is reopened after a backoff that doubles from
// `backoff_initial` to `backoff_max` and resets once connected. On a serial transport, SYNC0
// going unanswered `tries_per_baud` times moves to the next rate of kBaudFallback.
// Motors: ENABLE 1 after the handshake, and again (at most once a second) when the SIP shows the
// motors off without E-stop (a released E-stop leaves them off).
// Thread-safety: one thread. Nothing blocks longer than `read_timeout` (default 0) plus writes.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cadre/arcos/connection.hpp"
#include "cadre/arcos/odometry.hpp"
#include "cadre/arcos/packet.hpp"
#include "cadre/arcos/transport.hpp"

namespace cadre::arcos {

struct DriverConfig {
  ConnectionConfig connection;
  Millis refresh_period{300};
  Millis command_max_age{600};
  Millis link_timeout{2000};
  Millis backoff_initial{500};
  Millis backoff_max{8000};
  Millis read_timeout{0};
  int tries_per_baud = 3;
};

struct SonarRange {
  double range_m = 0.0;
  TimePoint stamp{};
};

struct BaseState {
  LinkState link = LinkState::kIdle;
  bool connected = false;
  std::optional<RobotIdentity> identity;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();       // x m, y m, theta rad in (-pi, pi]
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();   // v m/s, w rad/s (measured)
  std::vector<std::optional<SonarRange>> sonar;         // by sonar number; nullopt: never read
  std::uint8_t front_bumpers = 0, rear_bumpers = 0;
  bool left_stalled = false, right_stalled = false;
  bool estop = false;
  bool motors_enabled = false;
  double battery_v = 0.0;
  std::optional<TimePoint> last_sip;
  std::uint64_t sips = 0;
  bool commanding_stop = true;        // the last command sent was VEL 0 / RVEL 0 by the watchdog rule
  std::uint32_t links_lost = 0;
  std::uint32_t connects = 0;
  std::string last_error;
  StreamDecoder::Stats decoder;
};

class BaseDriver {
 public:
  using TransportFactory = std::function<Result<std::unique_ptr<Transport>>()>;

  BaseDriver(DriverConfig config, TransportFactory factory);

  // Opens the transport and starts the handshake. An error is also recorded and retried by step().
  Result<void> connect(TimePoint now);
  void step(TimePoint now);
  // v in m/s, w in rad/s; clamped to the robot's maxima.
  void set_velocity(double v, double w, TimePoint now);
  // No valid assignment: stop now and keep stopped.
  void clear_command(TimePoint now);
  // STOP, ENABLE 0, CLOSE; the transport is closed and not reopened.
  void disconnect();

  [[nodiscard]] const BaseState& state() const { return state_; }
  [[nodiscard]] const Connection& connection() const { return connection_; }
  [[nodiscard]] std::vector<std::string> take_events();

 private:
  void open_link(TimePoint now);
  void lose_link(TimePoint now, const std::string& why);
  void handle_sip(const StandardSip& sip, TimePoint now);
  void flush(TimePoint now);
  void watchdog(TimePoint now);
  void send(std::vector<std::uint8_t> frame) { pending_.push_back(std::move(frame)); }

  DriverConfig config_;
  TransportFactory factory_;
  std::unique_ptr<Transport> transport_;
  StreamDecoder decoder_;
  Connection connection_;
  std::optional<Odometry> odometry_;
  BaseState state_;
  std::vector<std::vector<std::uint8_t>> pending_;
  std::vector<std::string> events_;
  bool wanted_ = false;               // connect() called and not disconnect()
  TimePoint next_open_{};
  Millis backoff_{0};
  std::size_t baud_index_ = 0;
  TimePoint last_rx_{};
  std::optional<TimePoint> last_sent_command_;
  std::optional<std::pair<int, int>> last_sent_values_;
  std::optional<TimePoint> last_enable_;
  // The wanted command.
  std::optional<std::pair<double, double>> command_;   // v m/s, w rad/s
  TimePoint command_time_{};
};

}  // namespace cadre::arcos
