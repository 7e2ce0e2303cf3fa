// Per-model conversion factors, chosen by the SYNC2 subtype string (notes §1.7).
//
//   auto p = params_for_subtype("P3AT-SH");   // case-insensitive; p->dist_conv == 1.0
//
// Known: "p3at" (old P2OS/uARCS: 0.465 mm per distance unit) and "p3at-sh" (ARCOS on H8S: 1.0).
// Any other subtype starting with "p3at" gets the p3at-sh values and `guessed = true` (the notes'
// rule: "default to p3at-sh values for unknown P3-AT variants only with a warning"); the caller
// logs the warning. Anything else is kNotFound (as RosAria's "Have no parameters for this robot").
// Pure. Thread-safety: none needed.
#pragma once

#include <string>
#include <string_view>

#include "cadre/common/error.hpp"

namespace cadre::arcos {

struct RobotParams {
  std::string subtype;             // lower-cased, as the robot sent it
  bool guessed = false;            // an unknown P3-AT variant given p3at-sh values
  double angle_conv = 0.001534;    // rad per angle unit (2 pi / 4096)
  double dist_conv = 1.0;          // mm per odometry unit
  double vel_conv = 1.0;           // mm/s per velocity unit
  double range_conv = 1.0;         // mm per sonar unit
  double diff_conv = 0.0034;       // (right - left) / 2 * diff_conv = rad/s
  int vel2_divisor = 20;           // mm/s per VEL2 unit
  double max_velocity = 1200.0;    // mm/s
  double max_rot_velocity = 300.0; // deg/s
  int sonar_count = 16;
};

[[nodiscard]] Result<RobotParams> params_for_subtype(std::string_view subtype);

}  // namespace cadre::arcos
