// ARIA-style odometry from the SIP's raw X, Y, theta (notes §1.6, "Odometry integration and wrap").
//
//   Odometry odo(params);
//   odo.update(sip.x, sip.y, sip.theta);      // every SIP
//   Eigen::Vector3d pose = odo.pose();        // x mm, y mm, theta rad in (-pi, pi]
//
// X and Y: the low 15 bits; the delta from the previous raw value is wrapped (> 0x1000: -0x8000,
// < -0x1000: +0x8000), multiplied by DistConvFactor and accumulated in double, so a long patrol
// never wraps. Theta: the delta is taken modulo 4096 angle units into [-2048, 2048) (works for
// 12-bit and s16 headings), accumulated, normalized to (-pi, pi]. The first SIP sets the pose:
// X and Y as signed 15-bit values (so a robot just behind its origin is at small negative x, not
// 15 m ahead), theta as is. Per-SIP motion must stay under 0x1000 units (4 m at 1 mm/unit; the
// robot covers 120 mm per 100 ms SIP at full speed). reset() forgets the raw state (use after SETO).
// Pure. Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "cadre/arcos/robot_params.hpp"

namespace cadre::arcos {

[[nodiscard]] double normalize_angle(double rad);   // into (-pi, pi]

class Odometry {
 public:
  explicit Odometry(const RobotParams& params) : params_(params) {}
  void update(std::uint16_t raw_x, std::uint16_t raw_y, std::int16_t raw_theta);
  void reset();
  [[nodiscard]] bool initialized() const { return last_.has_value(); }
  // x, y in mm; theta in rad, (-pi, pi].
  [[nodiscard]] const Eigen::Vector3d& pose() const { return pose_; }
  // Total distance travelled (mm), |delta| summed: for tests and health.
  [[nodiscard]] double distance() const { return distance_; }

 private:
  struct Raw {
    int x, y, theta;
  };
  RobotParams params_;
  std::optional<Raw> last_;
  Eigen::Vector3d pose_ = Eigen::Vector3d::Zero();
  double distance_ = 0.0;
};

}  // namespace cadre::arcos
