// A pure-pursuit controller that follows a polyline, and a go-to-point built on it.
//
//   PathFollower f{coverage_path(area, 2.0), FollowerParams{.max_speed = 0.4}};
//   VelocityCommand c = f.step(pose);     // pose: x, y, theta (m, m, rad)
//   if (f.done()) ...
//
// The follower tracks its progress as an arc length along the path that only moves forward:
// each step projects the robot onto the path within a window of `search_window` metres ahead of
// the last progress (so a path that doubles back on itself is not short-cut), then aims at the
// point `lookahead` further on. Heading error beyond `turn_in_place` turns on the spot; else the
// pure-pursuit curvature 2 sin(alpha) / L gives w = v * curvature, both clamped. Speed falls
// linearly within `slow_radius` of the end. A robot pushed off the path (another role had the
// base) steers back to the point ahead of its last progress.
// Deterministic; O(path segments in the window) per step. Thread-safety: none (one owner).
#pragma once

#include <cstddef>

#include <Eigen/Core>

#include "cadre/bridge/geometry.hpp"

namespace cadre::bridge {

struct VelocityCommand {
  double v = 0.0;  // m/s, forward
  double w = 0.0;  // rad/s, counter-clockwise
  bool operator==(const VelocityCommand&) const = default;
};

struct FollowerParams {
  double max_speed = 0.4;          // m/s
  double max_turn_rate = 1.0;      // rad/s
  double lookahead = 0.8;          // m
  double goal_tolerance = 0.25;    // m: done within this of the end
  double turn_in_place = 1.0;      // rad of heading error
  double heading_gain = 1.5;       // w = gain * alpha when turning in place
  double slow_radius = 1.0;        // m
  double search_window = 3.0;      // m of path ahead of the progress searched for the projection
};

class PathFollower {
 public:
  PathFollower() = default;
  PathFollower(Path path, FollowerParams params);

  // One control step from the pose (x, y, theta). Stopped (0, 0) once done.
  [[nodiscard]] VelocityCommand step(const Eigen::Vector3d& pose);
  [[nodiscard]] bool done() const { return done_; }
  [[nodiscard]] double progress() const { return progress_; }  // metres along the path
  [[nodiscard]] double length() const { return cumulative_.empty() ? 0.0 : cumulative_.back(); }
  [[nodiscard]] const Path& path() const { return path_; }
  // Start again from the beginning of the path.
  void restart();

 private:
  [[nodiscard]] Eigen::Vector2d point_at(double s) const;

  Path path_;
  FollowerParams params_;
  std::vector<double> cumulative_;
  double progress_ = 0.0;
  bool done_ = true;
};

// The point `standoff` short of `target` on the line from `from`: where to stop in front of an object.
[[nodiscard]] Eigen::Vector2d standoff_point(const Eigen::Vector2d& from, const Eigen::Vector2d& target, double standoff);

}  // namespace cadre::bridge
