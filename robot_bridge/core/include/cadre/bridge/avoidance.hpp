// Local avoidance from the P3-AT's sonar ring and bumpers, after ARIA's avoid actions
// (ArActionLimiterForwards, ArActionAvoidFront, ArActionBumpers): stop, slow, steer around.
//
//   RangeSensing r;  r.sonar_m = {..16 readings..};   // fresh ones only (the bridge filters by age)
//   AvoidResult a = avoid(VelocityCommand{0.4, 0.0}, r, nav);     // nav: NavigationParams
//   base.set_velocity(a.command.v, a.command.w);
//
// The readings become points in the robot frame (kP3atSonars: AriaCoda params/p3at.p, x ahead,
// y left, m; a range is measured from its transducer along its heading; beyond
// avoid.max_sonar_range is no echo). The corridor is the robot's width plus side_margin each side;
// the front clearance is the least (x - front_extent) of the points ahead in it, the rear one the
// same behind. Rules, forward (v > 0): clearance < stop_distance or a front bumper pressed: v = 0
// (turning is left as asked, so a follower can turn away; `stopped`); clearance < slow_distance:
// v at most max(creep_speed, v * (clearance - stop) / (slow - stop)); clearance < avoid_distance:
// w += turn_rate * (avoid - clearance) / (avoid - stop) towards the side whose front quarter
// (sonars with x > 0) reads farther (`steered`). Backward (v < 0): the rear clearance and bumpers
// stop it the same way. No readings: the command passes unchanged. Pure. Thread-safety: none needed.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge/path_follower.hpp"

namespace cadre::bridge {

struct SonarPose {
  double x = 0.0, y = 0.0;   // m, robot frame
  double heading = 0.0;      // rad, counter-clockwise from ahead
};

// The P3-AT's 16 sonars: 0-7 front (left to right), 8-15 rear (right to left).
inline constexpr double kDeg = 3.14159265358979323846 / 180.0;
inline constexpr std::array<SonarPose, 16> kP3atSonars{{
    {0.147, 0.136, 90 * kDeg},    {0.193, 0.119, 50 * kDeg},    {0.227, 0.079, 30 * kDeg},
    {0.245, 0.027, 10 * kDeg},    {0.245, -0.027, -10 * kDeg},  {0.227, -0.079, -30 * kDeg},
    {0.193, -0.119, -50 * kDeg},  {0.147, -0.136, -90 * kDeg},  {-0.144, -0.136, -90 * kDeg},
    {-0.189, -0.119, -130 * kDeg}, {-0.223, -0.079, -150 * kDeg}, {-0.241, -0.027, -170 * kDeg},
    {-0.241, 0.027, 170 * kDeg},  {-0.223, 0.079, 150 * kDeg},  {-0.189, 0.119, 130 * kDeg},
    {-0.144, 0.136, 90 * kDeg},
}};

// What the base's range sensors say now (Perception::ranges).
struct RangeSensing {
  std::vector<std::optional<double>> sonar_m;   // by sonar number; nullopt: no fresh reading
  std::uint8_t front_bumpers = 0;               // SIP bits, one per bumper
  std::uint8_t rear_bumpers = 0;
  bool stalled = false;                         // a wheel stalled (SIP stall flags)
};

// The echo points of the fresh readings within max_sonar_range, robot frame (m).
[[nodiscard]] std::vector<Eigen::Vector2d> sonar_points(const RangeSensing& r, const AvoidParams& params);

struct AvoidResult {
  VelocityCommand command;
  double front_clearance = std::numeric_limits<double>::infinity();   // m beyond front_extent
  double rear_clearance = std::numeric_limits<double>::infinity();
  bool stopped = false;   // the avoidance took the wanted motion away (held)
  bool steered = false;   // it added a turn
};

[[nodiscard]] AvoidResult avoid(const VelocityCommand& wanted, const RangeSensing& r, const NavigationParams& nav);

}  // namespace cadre::bridge
