// P3atEmulator: the robot side of ARCOS, a stand-in P3-AT controller for tests and cadre-sim.
// It speaks over any file descriptor (a socketpair end, a pty master, an accepted TCP socket)
// and is stepped with an injected clock: no threads, no sleeps, no clock reads.
//
//   P3atEmulator robot(EmulatorConfig{}, now);
//   robot.attach(UniqueFd(fd), LinkKind::kNetwork);  // a TCP client (MobileSim's rules); kSerial: a cable
//   loop: robot.step(now);                  // reads commands, answers, integrates, sends SIPs
//         wake again by robot.next_due()    // the next SIP is due then (a steady sip_period)
//   robot.set_estop(true);                  // fault knobs: set_stall, set_link_cut, set_estop
//
// Behaviour (notes §1.4, §1.5, §1.8): closed, it answers SYNC0 (echo 0), SYNC1 (echo 1, only after
// SYNC0), SYNC2 (name, class, subtype, only after SYNC1); then OPEN starts a session: a SIP every
// sip_period, sonar on (as MobileSim), motors off until ENABLE, the session's motion limits reset
// to the config's. Open, command 0 is PULSE (no reply: a client syncing an open robot only sees
// SIPs). Understood: CLOSE, ENABLE (refused while E-stopped), SONAR, VEL, RVEL, ROTATE, VEL2, MOVE,
// HEAD, DHEAD, SETV, SETRV, SETA, SETRA, STOP, ESTOP, SETO, CONFIG (a 0x20 reply with the
// acceleration limits, PwmMax and a firmware string); others are counted and ignored.
// Motion: ARCOS's two independent controllers. Translation is in velocity mode (VEL, VEL2, STOP)
// or position mode (MOVE: drive that many mm, profiled by SETV's max velocity and SETA's
// acceleration / deceleration, then stop); rotation in velocity mode (RVEL, ROTATE, VEL2) or
// heading mode (HEAD: turn to an absolute odometry heading in degrees, DHEAD: by a relative one,
// the shorter way, profiled by SETRV and SETRA). VEL and RVEL are capped by SETV / SETRV (which
// start at the robot's top speeds). Velocity commands take effect at once unless
// `ramp_velocity_commands` (then SETA/SETRA ramp them too, as real firmware does). The pose is
// integrated as a unicycle in 10 ms sub-steps; the SIP's odometry is that pose, with no noise.
// Safety: the firmware watchdog stops the robot after `watchdog` without any command in the
// session. A stalled motor or a pressed E-stop stops motion. A cut link loses the bytes sent
// while it is cut (they are read and dropped, never replayed). The link kind decides what losing
// the link means: kSerial (a cable) leaves the controller's session as it is; kNetwork (a TCP
// client, as MobileSim / AMRISim) ends the session and stops the motors on EOF, on a new
// connection that replaces it and on CLOSE (which also closes the socket): the next client must
// SYNC again. Odometry is never reset by a session's end.
// Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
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

// What the fd is: a serial cable (pty, socketpair standing in for one) or a TCP client.
enum class LinkKind { kSerial, kNetwork };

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
  // Motion limits at the start of each session (SETV, SETRV, SETA, SETRA change them until the
  // session ends); 0 for a velocity means the subtype's top speed (1200 mm/s, 300 deg/s on a P3-AT).
  double max_velocity = 0.0;          // mm/s
  double max_rot_velocity = 0.0;      // deg/s
  double trans_accel = 300.0, trans_decel = 300.0;   // mm/s^2
  double rot_accel = 100.0, rot_decel = 100.0;       // deg/s^2
  double trans_accel_top = 1000.0;    // mm/s^2, the cap on SETA (CONFIG TransAccelTop)
  double rot_accel_top = 300.0;       // deg/s^2, the cap on SETRA (CONFIG RotAccelTop)
  std::uint16_t pwm_max = 1000;
  std::string firmware = "S.cadre-sim ARCOS 1.0";   // CONFIG's firmware version ("S." = a simulator)
  bool ramp_velocity_commands = false;   // VEL/RVEL/VEL2/STOP follow SETA/SETRA too
};

class P3atEmulator {
 public:
  P3atEmulator(EmulatorConfig config, TimePoint now);

  // A new link; with kNetwork an open session of an earlier link ends (unless this is the very
  // first link and start_open is set: a robot some earlier client left open).
  void attach(arcos::UniqueFd fd, LinkKind kind = LinkKind::kSerial);
  void detach();
  void step(TimePoint now);

  // Fault knobs.
  void set_stall(bool left, bool right);
  void set_link_cut(bool cut);     // nothing answered; bytes that arrive meanwhile are lost
  void set_estop(bool pressed);    // pressed: motors off, stops; released: motors stay off until ENABLE
  void set_sonar_range(int number, std::uint16_t range_mm);
  // The controller loses power (cadre-sim's kill): the session ends, motors off, stopped; the
  // link stays (a client still connected must SYNC again). Odometry is kept.
  void end_session() { close_session(); }
  // The world moves the true pose (mm, mm, rad), e.g. back out of an obstacle it ran into;
  // odometry is not told (the wheels turned), as when a real base pushes against a wall.
  void set_pose(const Eigen::Vector3d& pose) { pose_ = pose; }

  // Observation.
  [[nodiscard]] bool is_open() const { return open_; }
  [[nodiscard]] bool motors_enabled() const { return motors_; }
  [[nodiscard]] const Eigen::Vector3d& pose() const { return pose_; }   // mm, mm, rad
  // The velocity-mode set points (in position / heading mode: the profile's velocity now).
  [[nodiscard]] double commanded_v() const;                             // mm/s
  [[nodiscard]] double commanded_w() const;                             // rad/s
  [[nodiscard]] double velocity() const { return v_; }                  // mm/s, the wheels now
  [[nodiscard]] double rot_velocity() const { return w_; }              // rad/s
  [[nodiscard]] bool move_pending() const { return trans_mode_ == TransMode::kMove; }
  [[nodiscard]] bool heading_pending() const { return rot_mode_ == RotMode::kHeading; }
  [[nodiscard]] double max_velocity() const { return max_v_; }          // mm/s (SETV)
  [[nodiscard]] double max_rot_velocity() const { return max_w_; }      // rad/s (SETRV)
  [[nodiscard]] bool sonar_enabled() const { return sonar_; }
  // When step() must run next: the next SIP (max() when closed). cadre-sim wakes for it.
  [[nodiscard]] TimePoint next_due() const;
  [[nodiscard]] std::uint64_t bytes_lost() const { return bytes_lost_; }   // read while cut
  [[nodiscard]] int sessions_ended_by_link() const { return link_ends_; }  // kNetwork EOF/replace/CLOSE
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
  void link_lost();
  void drain_link();
  void sub_step(double dt);
  void stop();   // STOP: both controllers to velocity mode, set points 0 (ramped if configured)
  void halt();   // stop() and the wheels at 0 at once (E-stop, watchdog, session end)
  [[nodiscard]] bool can_move() const { return open_ && motors_ && !estop_ && !stall_left_ && !stall_right_; }
  [[nodiscard]] bool motion_active() const;
  void reset_limits();

  enum class TransMode { kVelocity, kMove };
  enum class RotMode { kVelocity, kHeading };

  EmulatorConfig config_;
  arcos::RobotParams params_;
  std::unique_ptr<arcos::FdTransport> link_;
  LinkKind link_kind_ = LinkKind::kSerial;
  bool ever_attached_ = false;
  arcos::StreamDecoder decoder_;
  bool link_cut_ = false;
  bool open_ = false;
  int sync_stage_ = 0;   // next SYNC expected when closed: 0, 1, 2; 3 = synced, waiting for OPEN
  bool motors_ = false, sonar_ = false, estop_ = false;
  bool stall_left_ = false, stall_right_ = false;
  TransMode trans_mode_ = TransMode::kVelocity;
  RotMode rot_mode_ = RotMode::kVelocity;
  double v_cmd_ = 0.0, w_cmd_ = 0.0;   // velocity-mode set points, mm/s and rad/s
  double v_ = 0.0, w_ = 0.0;           // the wheels now, mm/s and rad/s
  double move_left_ = 0.0;             // MOVE: mm still to go (signed)
  double heading_target_ = 0.0;        // HEAD/DHEAD: the true heading to reach, rad
  double max_v_ = 0.0, max_w_ = 0.0;   // SETV mm/s, SETRV rad/s
  double acc_ = 0.0, dec_ = 0.0, racc_ = 0.0, rdec_ = 0.0;   // mm/s^2, rad/s^2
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
  int link_ends_ = 0;
  std::uint64_t bytes_lost_ = 0;
};

}  // namespace cadre::p3at_emulator
