#include "cadre/bridge/path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cadre::bridge {

PathFollower::PathFollower(Path path, FollowerParams params) : path_(std::move(path)), params_(params) {
  cumulative_.reserve(path_.size());
  double s = 0.0;
  for (std::size_t i = 0; i < path_.size(); ++i) {
    if (i > 0) s += (path_[i] - path_[i - 1]).norm();
    cumulative_.push_back(s);
  }
  done_ = path_.empty();
}

void PathFollower::restart() {
  progress_ = 0.0;
  done_ = path_.empty();
}

Eigen::Vector2d PathFollower::point_at(double s) const {
  if (path_.size() == 1 || s <= 0.0) return path_.front();
  if (s >= cumulative_.back()) return path_.back();
  auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const auto i = static_cast<std::size_t>(it - cumulative_.begin());  // cumulative_[i-1] <= s < cumulative_[i]
  const double seg = cumulative_[i] - cumulative_[i - 1];
  const double t = seg > 0.0 ? (s - cumulative_[i - 1]) / seg : 0.0;
  return path_[i - 1] + t * (path_[i] - path_[i - 1]);
}

VelocityCommand PathFollower::step(const Eigen::Vector3d& pose) {
  if (done_) return {};
  const Eigen::Vector2d pos = pose.head<2>();
  const double theta = pose.z();
  const double total = length();

  // Forward-only projection within the search window.
  if (path_.size() >= 2) {
    const double window_end = progress_ + params_.search_window;
    double best_d = std::numeric_limits<double>::infinity();
    double best_s = progress_;
    for (std::size_t i = 0; i + 1 < path_.size(); ++i) {
      if (cumulative_[i + 1] < progress_) continue;
      if (cumulative_[i] > window_end) break;
      const Eigen::Vector2d a = path_[i];
      const Eigen::Vector2d ab = path_[i + 1] - a;
      const double len2 = ab.squaredNorm();
      double t = len2 > 0.0 ? (pos - a).dot(ab) / len2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      double s = cumulative_[i] + t * (cumulative_[i + 1] - cumulative_[i]);
      s = std::clamp(s, progress_, window_end);
      const double d = (pos - point_at(s)).norm();
      if (d < best_d - 1e-12) {
        best_d = d;
        best_s = s;
      }
    }
    // Only advance when the robot is actually near the path: a robot far off it heads back to
    // where it left off instead of skipping ahead.
    if (best_d <= params_.lookahead) progress_ = std::max(progress_, best_s);
  }

  const Eigen::Vector2d end = path_.back();
  if (total - progress_ <= params_.goal_tolerance && (pos - end).norm() <= params_.goal_tolerance) {
    done_ = true;
    return {};
  }
  Eigen::Vector2d target = point_at(progress_ + params_.lookahead);
  if ((target - pos).norm() < 1e-9) target = end;
  const Eigen::Vector2d d = target - pos;
  const double alpha = wrap_angle(std::atan2(d.y(), d.x()) - theta);
  VelocityCommand c;
  if (std::abs(alpha) > params_.turn_in_place) {
    c.v = 0.0;
    c.w = std::clamp(params_.heading_gain * alpha, -params_.max_turn_rate, params_.max_turn_rate);
    return c;
  }
  const double to_end = (pos - end).norm();
  const double remaining = std::max(total - progress_, to_end);
  double v = params_.max_speed;
  if (remaining < params_.slow_radius && params_.slow_radius > 0.0) {
    v *= std::max(0.25, remaining / params_.slow_radius);
  }
  const double dist = std::max(d.norm(), 1e-6);
  const double curvature = 2.0 * std::sin(alpha) / dist;
  double w = v * curvature;
  if (std::abs(w) > params_.max_turn_rate) {
    // Keep the curvature, slow down instead.
    const double scale = params_.max_turn_rate / std::abs(w);
    w *= scale;
    v *= scale;
  }
  c.v = v;
  c.w = w;
  return c;
}

Eigen::Vector2d standoff_point(const Eigen::Vector2d& from, const Eigen::Vector2d& target, double standoff) {
  const Eigen::Vector2d d = target - from;
  const double n = d.norm();
  if (n <= standoff) return from;
  return target - d / n * standoff;
}

}  // namespace cadre::bridge
