// Robot -> client packets: the standard SIP (0x32 stopped, 0x33 moving), the SYNC2 reply (robot
// name, class, subtype) and the CONFIG reply (0x20). Parsers and encoders (the encoders serve the
// emulator and the tests), raw values only: unit conversion is RobotParams' and Odometry's job.
//
//   auto sip = parse_sip(packet);           // packet.type is 0x32 or 0x33
//   if (sip && sip->estop()) ...
//   Packet p = encode_sip(sip_value);       // round-trips through parse_sip
//
// Facts (notes §1.6, §1.5 step 4, CONFIG list at the end of §1.6): fields in order, all LE; the
// fields from BATTERYX10 on are read only if bytes remain (as ARIA does), so each is optional;
// stall/bumpers: low byte bit0 left stall, bits1-7 rear bumpers, high byte bit0 right stall,
// bits1-7 front bumpers; FLAGS bit0 motors enabled, bits1-4 sonar arrays, bit5 E-stop.
// Pure functions. Thread-safety: none needed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cadre/arcos/packet.hpp"

namespace cadre::arcos {

inline constexpr std::uint8_t kSipStopped = 0x32;
inline constexpr std::uint8_t kSipMoving = 0x33;
inline constexpr std::uint8_t kConfigPacket = 0x20;

[[nodiscard]] inline bool is_standard_sip(std::uint8_t type) { return type == kSipStopped || type == kSipMoving; }

struct SonarReading {
  std::uint8_t number = 0;
  std::uint16_t range = 0;   // raw; mm = range * RangeConvFactor
  friend bool operator==(const SonarReading&, const SonarReading&) = default;
};

struct StandardSip {
  bool moving = false;               // packet type 0x33
  std::uint16_t x = 0;               // raw odometry; the low 15 bits are used
  std::uint16_t y = 0;
  std::int16_t theta = 0;            // angle units (2 pi / 4096)
  std::int16_t left_vel = 0;         // raw; mm/s = raw * VelConvFactor
  std::int16_t right_vel = 0;
  std::uint8_t battery = 0;          // 0.1 V
  std::uint16_t stall_bumpers = 0;
  std::int16_t control = 0;
  std::uint16_t flags = 0;
  std::uint8_t compass = 0;          // 2 degrees per unit
  std::vector<SonarReading> sonars;  // only new readings
  std::uint8_t grip_state = 0;
  std::uint8_t an_port = 0;
  std::uint8_t analog = 0;
  std::uint8_t digin = 0;
  std::uint8_t digout = 0;
  // Optional tail, present only if the firmware sends it.
  std::optional<std::uint16_t> battery_x10;
  std::optional<std::uint8_t> charge_state;
  std::optional<std::int16_t> rot_vel;          // 0.1 deg/s
  std::optional<std::uint16_t> fault_flags;
  std::optional<std::int16_t> lat_vel;
  std::optional<std::int8_t> temperature;       // deg C, -127 = none
  std::optional<std::uint8_t> state_of_charge;  // percent

  [[nodiscard]] bool left_stalled() const { return (stall_bumpers & 0x0001) != 0; }
  [[nodiscard]] bool right_stalled() const { return (stall_bumpers & 0x0100) != 0; }
  [[nodiscard]] std::uint8_t rear_bumpers() const { return static_cast<std::uint8_t>((stall_bumpers & 0x00FE) >> 1); }
  [[nodiscard]] std::uint8_t front_bumpers() const { return static_cast<std::uint8_t>((stall_bumpers & 0xFE00) >> 9); }
  [[nodiscard]] bool motors_enabled() const { return (flags & 0x0001) != 0; }
  [[nodiscard]] std::uint8_t sonar_arrays() const { return static_cast<std::uint8_t>((flags >> 1) & 0x0F); }
  [[nodiscard]] bool estop() const { return (flags & 0x0020) != 0; }
  friend bool operator==(const StandardSip&, const StandardSip&) = default;
};

inline constexpr std::uint16_t kFlagMotorsEnabled = 0x0001;
inline constexpr std::uint16_t kFlagSonarArrays = 0x001E;
inline constexpr std::uint16_t kFlagEStop = 0x0020;
inline constexpr std::uint16_t kStallLeft = 0x0001;
inline constexpr std::uint16_t kStallRight = 0x0100;

[[nodiscard]] Result<StandardSip> parse_sip(const Packet& packet);
// The optional tail is written up to the last present field (earlier absent ones as zero).
// More sonar readings than fit a frame is kTooLarge.
[[nodiscard]] Result<Packet> encode_sip(const StandardSip& sip);

// SYNC2 reply: type 2, three NUL-terminated strings.
struct RobotIdentity {
  std::string name;       // "AMRISim", a robot's own name
  std::string robot_class;   // "Pioneer"
  std::string subtype;    // "p3at", "p3at-sh"
  friend bool operator==(const RobotIdentity&, const RobotIdentity&) = default;
};
[[nodiscard]] Result<RobotIdentity> parse_sync2_reply(const Packet& packet);
[[nodiscard]] Packet encode_sync2_reply(const RobotIdentity& id);

// CONFIG reply (0x20), the fields up to ResetBaud; later fields are optional and ignored.
struct RobotConfig {
  std::string robot_type, subtype, serial;
  std::uint8_t four_mots = 0;
  std::uint16_t rot_vel_top = 0, trans_vel_top = 0, rot_accel_top = 0, trans_accel_top = 0, pwm_max = 0;
  std::string name;
  std::uint8_t sip_cycle = 0, host_baud = 0, aux1_baud = 0;
  std::uint16_t has_gripper = 0, front_sonar = 0;
  std::uint8_t rear_sonar = 0;
  std::uint16_t low_battery = 0, rev_count = 0, watchdog = 0;
  std::uint8_t normal_mpacs = 0;
  std::uint16_t stall_val = 0, stall_count = 0, joy_vel = 0, joy_rot_vel = 0;
  std::uint16_t rot_vel_max = 0, trans_vel_max = 0;   // deg/s, mm/s
  std::uint16_t rot_accel = 0, rot_decel = 0, rot_kp = 0, rot_kv = 0, rot_ki = 0;
  std::uint16_t trans_accel = 0, trans_decel = 0, trans_kp = 0, trans_kv = 0, trans_ki = 0;
  std::uint8_t front_bumps = 0, rear_bumps = 0, has_charger = 0, sonar_cycle = 0, reset_baud = 0;
  friend bool operator==(const RobotConfig&, const RobotConfig&) = default;
};
[[nodiscard]] Result<RobotConfig> parse_config(const Packet& packet);
[[nodiscard]] Result<Packet> encode_config(const RobotConfig& config);

}  // namespace cadre::arcos
