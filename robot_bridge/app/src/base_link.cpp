#include "cadre/bridge_app/base_link.hpp"

#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace cadre::bridge_app {

Eigen::Vector3d compose(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::cos(a.z()), s = std::sin(a.z());
  return {a.x() + c * b.x() - s * b.y(), a.y() + s * b.x() + c * b.y(), std::remainder(a.z() + b.z(), 2.0 * std::numbers::pi)};
}

Eigen::Vector3d relative(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::cos(a.z()), s = std::sin(a.z());
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  return {c * dx + s * dy, -s * dx + c * dy, std::remainder(b.z() - a.z(), 2.0 * std::numbers::pi)};
}

BaseLink::BaseLink(const Eigen::Vector3d& start_pose) : anchor_world_(start_pose), last_world_(start_pose) {}

Eigen::Vector3d BaseLink::world_pose(const arcos::BaseState& s) const {
  if (reanchor_after_sips_ || seen_connects_ == 0) return last_world_;
  return compose(anchor_world_, relative(anchor_odom_, s.pose));
}

std::vector<std::string> BaseLink::update(const arcos::BaseState& s, const arcos::Connection& c,
                                          std::vector<std::string> driver_events) {
  std::vector<std::string> out;
  for (auto& e : driver_events) out.push_back("base: " + e);
  if (s.links_lost > seen_losses_) {
    seen_losses_ = s.links_lost;
    out.push_back(fmt::format("base: link lost ({} so far): {}; world pose held at ({:.2f}, {:.2f}, {:.2f})",
                              s.links_lost, s.last_error, last_world_.x(), last_world_.y(), last_world_.z()));
  }
  if (s.connects > seen_connects_) {
    const bool first = seen_connects_ == 0;
    seen_connects_ = s.connects;
    if (s.identity) {
      out.push_back(fmt::format("base: handshake done: '{}' class '{}' subtype '{}' (connection {})", s.identity->name,
                                s.identity->robot_class, s.identity->subtype, s.connects));
    }
    if (const auto& p = c.params()) {
      out.push_back(fmt::format("base: subtype '{}'{}: {} mm per odometry unit, {} mm/s per velocity unit, {} "
                                "sonars, max {} mm/s and {} deg/s",
                                p->subtype, p->guessed ? " (unknown: p3at-sh values)" : "", p->dist_conv, p->vel_conv,
                                p->sonar_count, p->max_velocity, p->max_rot_velocity));
    }
    if (const auto& k = c.config()) {
      out.push_back(fmt::format("base: CONFIG: type '{}' subtype '{}' serial '{}' name '{}'; max {} mm/s, {} deg/s; "
                                "accel {} / decel {} mm/s2; sip cycle {} ms; sonar front {} rear {}; watchdog {} ms",
                                k->robot_type, k->subtype, k->serial, k->name, k->trans_vel_max, k->rot_vel_max,
                                k->trans_accel, k->trans_decel, k->sip_cycle, k->front_sonar, k->rear_sonar,
                                k->watchdog));
    } else {
      out.push_back("base: no CONFIG reply (the subtype's parameters are used)");
    }
    if (!first) reanchor_after_sips_ = s.sips;
  }
  if (reanchor_after_sips_ && s.sips > *reanchor_after_sips_) {
    reanchor_after_sips_.reset();
    anchor_world_ = last_world_;
    anchor_odom_ = s.pose;
    ++reanchors_;
    out.push_back(fmt::format("base: reconnected: odometry re-anchored, world pose kept at ({:.2f}, {:.2f}, {:.2f}) "
                              "(odometry now reads ({:.3f}, {:.3f}, {:.3f}))",
                              anchor_world_.x(), anchor_world_.y(), anchor_world_.z(), s.pose.x(), s.pose.y(),
                              s.pose.z()));
  }
  if (s.connected && !reanchor_after_sips_) last_world_ = world_pose(s);
  return out;
}

bridge::RangeSensing BaseLink::sensing(const arcos::BaseState& s, arcos::TimePoint now, double max_age_s) {
  bridge::RangeSensing r;
  if (!s.connected) return r;
  r.sonar_m.resize(s.sonar.size());
  for (std::size_t i = 0; i < s.sonar.size(); ++i) {
    const auto& x = s.sonar[i];
    if (x && std::chrono::duration<double>(now - x->stamp).count() <= max_age_s) r.sonar_m[i] = x->range_m;
  }
  r.front_bumpers = s.front_bumpers;
  r.rear_bumpers = s.rear_bumpers;
  r.stalled = s.left_stalled || s.right_stalled;
  return r;
}

}  // namespace cadre::bridge_app
