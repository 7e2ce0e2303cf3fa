// P3atEmulator: the robot side of ARCOS, a stand-in P3-AT controller for tests and cadre-sim.
// It speaks over any file descriptor (a socketpair end, a pty master, an accepted TCP socket)
// and is stepped with an injected clock: no threads, no sleeps, no clock reads.
//
//   P3atEmulator robot(EmulatorConfig{}, now);
//   robot.attach(UniqueFd(fd));          // the link; attach() again after a replug
//   loop: robot.step(now);               // reads commands, answers, integrates, sends SIPs
//   robot.set_estop(true);               // fault knobs: set_stall, set_link_cut, set_estop
//
// Behaviour (notes §1.5, §1.8): closed, it answers SYNC0 (echo 0), SYNC1 (echo 1, only after
// SYNC0), SYNC2 (name, class, subtype, only after SYNC1); then OPEN starts a SIP every sip_period.
// Open, command 0 is PULSE (no reply: a client syncing an open robot only sees SIPs), CLOSE stops
// the robot, turns motors and sonar off and ends the session. ENABLE (refused while E-stopped),
// SONAR, VEL, RVEL, ROTATE, VEL2, STOP, ESTOP, SETO and CONFIG are understood; others are counted
// and ignored. Velocities take effect at once (no acceleration ramp) and integrate into the pose
// as a unicycle; the SIP's odometry is that pose, with no noise. The firmware watchdog stops the
// robot after `watchdog` without any command. A stalled motor or a pressed E-stop stops motion.
// The link is the serial cable: losing it (EOF, EIO) does not change the controller's state.
// Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cadre/arcos/packet.hpp"
#include "cadre/arcos/robot_params.hpp"
#include "cadre/arcos/sip.hpp"
#include "cadre/arcos/time.hpp"
#include "cadre/arcos/transport.hpp"

namespace cadre::p3at_emulator {

using arcos::Millis;
using arcos::TimePoint;

struct EmulatorConfig {
  arcos::RobotIdentity identity{"cadre-p3at", "Pioneer", "p3at-sh"};
  Millis sip_period{100};
  Millis watchdog{2000};
  double battery_v = 13.0;
  bool start_open = false;        // as if a previous client left it open
  int sonars_per_sip = 4;         // the ring is split across SIPs (as AMRISim does)
  // The true pose at power-on (mm, mm, rad; cadre-sim's world frame). Odometry starts at 0 there,
  // as on a real base: the SIP reports the pose relative to this until the client sends SETO.
  Eigen::Vector3d start_pose = Eigen::Vector3d::Zero();
};

class P3atEmulator {
 public:
  P3atEmulator(EmulatorConfig config, TimePoint now);

  void attach(arcos::UniqueFd fd);
  void detach();
  void step(TimePoint now);

  // Fault knobs.
  void set_stall(bool left, bool right);
  void set_link_cut(bool cut);     // stop reading and answering; bytes stay in the kernel buffer
  void set_estop(bool pressed);    // pressed: motors off, stops; released: motors stay off until ENABLE
  void set_sonar_range(int number, std::uint16_t range_mm);
  // The world moves the true pose (mm, mm, rad), e.g. back out of an obstacle it ran into;
  // odometry is not told (the wheels turned), as when a real base pushes against a wall.
  void set_pose(const Eigen::Vector3d& pose) { pose_ = pose; }

  // Observation.
  [[nodiscard]] bool is_open() const { return open_; }
  [[nodiscard]] bool motors_enabled() const { return motors_; }
  [[nodiscard]] const Eigen::Vector3d& pose() const { return pose_; }   // mm, mm, rad
  [[nodiscard]] double commanded_v() const { return v_; }               // mm/s
  [[nodiscard]] double commanded_w() const { return w_; }               // rad/s
  [[nodiscard]] int commands_received(std::uint8_t number) const;
  [[nodiscard]] std::uint64_t sips_sent() const { return sips_sent_; }
  [[nodiscard]] int watchdog_trips() const { return watchdog_trips_; }
  // The longest time between two commands while open (the client's keep-alive, measured).
  [[nodiscard]] Millis longest_command_gap() const { return longest_gap_; }
  [[nodiscard]] int sessions_opened() const { return sessions_; }
  [[nodiscard]] const arcos::StreamDecoder::Stats& decoder_stats() const { return decoder_.stats(); }
  [[nodiscard]] bool attached() const { return link_ != nullptr; }
  [[nodiscard]] const arcos::RobotParams& params() const { return params_; }

 private:
  void handle(const arcos::Packet& packet, TimePoint now);
  void integrate(TimePoint now);
  void send_sip();
  void send(const arcos::Packet& p);
  void send_raw(const std::vector<std::uint8_t>& frame);
  void close_session();
  void stop() { v_ = 0.0, w_ = 0.0; }

  EmulatorConfig config_;
  arcos::RobotParams params_;
  std::unique_ptr<arcos::FdTransport> link_;
  arcos::StreamDecoder decoder_;
  bool link_cut_ = false;
  bool open_ = false;
  int sync_stage_ = 0;   // next SYNC expected when closed: 0, 1, 2; 3 = synced, waiting for OPEN
  bool motors_ = false, sonar_ = false, estop_ = false;
  bool stall_left_ = false, stall_right_ = false;
  double v_ = 0.0, w_ = 0.0;   // commanded, mm/s and rad/s
  Eigen::Vector3d pose_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d odo_origin_ = Eigen::Vector3d::Zero();   // SETO
  TimePoint last_integrate_;
  TimePoint next_sip_;
  TimePoint last_command_;
  std::vector<std::uint16_t> sonar_ranges_;
  std::size_t next_sonar_ = 0;
  std::map<std::uint8_t, int> received_;
  std::uint64_t sips_sent_ = 0;
  int watchdog_trips_ = 0;
  Millis longest_gap_{0};
  int sessions_ = 0;
};

}  // namespace cadre::p3at_emulator
