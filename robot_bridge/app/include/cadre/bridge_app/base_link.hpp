// BaseLink: what the bridge makes of its P3-AT base beyond the ARCOS driver: the world pose,
// kept across reconnects by re-anchoring odometry; the sonar ring, bumpers and stall flags as the
// navigation's RangeSensing; and log lines for the link's connect, loss, handshake, subtype and
// CONFIG.
//
//   BaseLink link{start_pose};                       // where odometry's origin is in the world
//   loop: base.step(now);
//         for (auto& line : link.update(base.state(), base.connection(), base.take_events())) log(line);
//         perception.pose = link.world_pose(base.state());
//         perception.ranges = BaseLink::sensing(base.state(), now, cfg.navigation.avoid.sonar_max_age_s);
//
// Pose rule: world = anchor_world (+) (anchor_odom^-1 (+) odom), SE(2). The first connection
// anchors odometry's origin at the start pose (anchor_odom = 0: the base's odometry starts there,
// as cadre-sim's and a freshly powered robot's do). A later connection (a reconnect) re-anchors at
// its first SIP: anchor_world = the world pose when the link was lost, anchor_odom = that SIP's
// odometry (a controller may restart its odometry on a new session, or a bridge driver starts a
// new integration); until that SIP the world pose holds. So a robot that only lost its link does
// not jump back to --start-pose. (Motion while the link was down is lost: dead reckoning cannot
// know it.) Sensing: readings younger than max_age_s only, by sonar number; the bumper bits and
// either wheel's stall flag as the SIP reports them; nothing when not connected.
// Thread-safety: one thread (the bridge's loop).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/bridge/avoidance.hpp"

namespace cadre::bridge_app {

class BaseLink {
 public:
  explicit BaseLink(const Eigen::Vector3d& start_pose);

  // After BaseDriver::step: follows connects and losses (re-anchoring on a reconnect) and returns
  // the log lines, the driver's own events first (each "base: ...").
  [[nodiscard]] std::vector<std::string> update(const arcos::BaseState& s, const arcos::Connection& c,
                                                std::vector<std::string> driver_events);
  [[nodiscard]] Eigen::Vector3d world_pose(const arcos::BaseState& s) const;
  [[nodiscard]] int reanchors() const { return reanchors_; }

  [[nodiscard]] static bridge::RangeSensing sensing(const arcos::BaseState& s, arcos::TimePoint now, double max_age_s);

 private:
  Eigen::Vector3d anchor_world_;
  Eigen::Vector3d anchor_odom_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_world_;
  std::uint32_t seen_connects_ = 0;
  std::uint32_t seen_losses_ = 0;
  std::optional<std::uint64_t> reanchor_after_sips_;   // pending: the first SIP beyond this count
  int reanchors_ = 0;
};

// SE(2): a (+) b, and the pose b expressed relative to a (a^-1 (+) b).
[[nodiscard]] Eigen::Vector3d compose(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
[[nodiscard]] Eigen::Vector3d relative(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace cadre::bridge_app
