#include "cadre/bridge/avoidance.hpp"

#include <algorithm>
#include <cmath>

namespace cadre::bridge {

std::vector<Eigen::Vector2d> sonar_points(const RangeSensing& r, const AvoidParams& params) {
  std::vector<Eigen::Vector2d> out;
  const std::size_t n = std::min(r.sonar_m.size(), kP3atSonars.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto& range = r.sonar_m[i];
    if (!range || !(*range >= 0.0) || *range > params.max_sonar_range) continue;
    const SonarPose& s = kP3atSonars[i];
    out.emplace_back(s.x + *range * std::cos(s.heading), s.y + *range * std::sin(s.heading));
  }
  return out;
}

AvoidResult avoid(const VelocityCommand& wanted, const RangeSensing& r, const NavigationParams& nav) {
  AvoidResult out;
  out.command = wanted;
  const AvoidParams& a = nav.avoid;
  if (!a.enabled) return out;
  const double corridor = nav.half_width + a.side_margin;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double left = kInf, right = kInf;   // nearest echo in the front-left / front-right quarter
  for (const auto& p : sonar_points(r, a)) {
    if (std::abs(p.y()) <= corridor) {
      if (p.x() > 0.0) out.front_clearance = std::min(out.front_clearance, std::max(0.0, p.x() - nav.front_extent));
      if (p.x() < 0.0) out.rear_clearance = std::min(out.rear_clearance, std::max(0.0, -p.x() - nav.front_extent));
    }
    if (p.x() > 0.0) (p.y() >= 0.0 ? left : right) = std::min(p.y() >= 0.0 ? left : right, p.norm());
  }
  VelocityCommand& c = out.command;
  if (c.v > 0.0) {
    const double f = out.front_clearance;
    if (r.front_bumpers != 0 || f < a.stop_distance) {
      c.v = 0.0;
      out.stopped = true;
    } else {
      if (f < a.slow_distance && a.slow_distance > a.stop_distance) {
        const double scale = (f - a.stop_distance) / (a.slow_distance - a.stop_distance);
        c.v = std::min(c.v, std::max(a.creep_speed, wanted.v * scale));
      }
      if (f < a.avoid_distance && a.avoid_distance > a.stop_distance) {
        const double strength = std::clamp((a.avoid_distance - f) / (a.avoid_distance - a.stop_distance), 0.0, 1.0);
        const double side = left > right ? 1.0 : left < right ? -1.0 : (wanted.w >= 0.0 ? 1.0 : -1.0);
        c.w += side * a.turn_rate * strength;
        out.steered = true;
      }
    }
  } else if (c.v < 0.0) {
    if (r.rear_bumpers != 0 || out.rear_clearance < a.stop_distance) {
      c.v = 0.0;
      out.stopped = true;
    }
  }
  return out;
}

}  // namespace cadre::bridge
