#include "cadre/bridge/pose_history.hpp"

#include <algorithm>

#include "cadre/bridge/geometry.hpp"

namespace cadre::bridge {

Eigen::Vector3d interpolate_pose(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double s) {
  const Eigen::Vector2d xy = a.head<2>() + s * (b.head<2>() - a.head<2>());
  return {xy.x(), xy.y(), wrap_angle(a.z() + s * wrap_angle(b.z() - a.z()))};
}

bool PoseHistory::record(TimePoint t, const Eigen::Vector3d& pose) {
  if (!samples_.empty() && t < samples_.back().t) return false;
  if (!samples_.empty() && t == samples_.back().t) {
    samples_.back().pose = pose;  // two samples at one instant: the later one stands
  } else {
    samples_.push_back({t, pose});
  }
  // Keep the samples within keep_ of the newest, and always the two newest.
  while (samples_.size() > 2 && samples_.front().t + keep_ < t) samples_.pop_front();
  return true;
}

std::optional<Eigen::Vector3d> PoseHistory::at(TimePoint t) const {
  if (samples_.empty() || t < samples_.front().t || t > samples_.back().t) return std::nullopt;
  // The first sample at or after t.
  auto after = std::lower_bound(samples_.begin(), samples_.end(), t, [](const Sample& s, TimePoint v) { return s.t < v; });
  if (after->t == t || after == samples_.begin()) return after->pose;
  const Sample& b = *after;
  const Sample& a = *std::prev(after);
  const double s = seconds_between(a.t, t) / seconds_between(a.t, b.t);
  return interpolate_pose(a.pose, b.pose, s);
}

std::optional<TimePoint> PoseHistory::newest() const {
  if (samples_.empty()) return std::nullopt;
  return samples_.back().t;
}

std::optional<Eigen::Vector3d> PoseHistory::newest_pose() const {
  if (samples_.empty()) return std::nullopt;
  return samples_.back().pose;
}

}  // namespace cadre::bridge
