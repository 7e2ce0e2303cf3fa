// PoseHistory: the robot's recent world poses, each with the time it was measured, so that a
// camera frame is placed from the pose the robot had when the frame was captured, not from the
// pose at the moment the frame is processed (which lags it by a SIP period and the camera's wait:
// at 1 rad/s, 0.3 s of lag puts an object 5 m away 1.5 m off).
//
//   PoseHistory h;                                  // keeps the last 3 s
//   h.record(sip_time, world_pose);                 // at every new odometry sample (SIP)
//   if (auto p = h.at(frame.capture_time)) place(detections, *p);   // interpolated
//   else if (h.newest() && *h.newest() < capture)  ... wait for the next sample (or give up)
//
// at(t): for t between two samples, the pose linearly interpolated between them (x, y linearly,
// theta along the shorter arc); exactly a sample's time gives that sample; t before the oldest
// sample kept or after the newest: nullopt (the caller waits for the next sample, or takes
// newest_pose() after a bound). Samples must come in time order: a sample older than the newest
// is ignored (returns false). Complexity: record amortised O(1), at O(log n) (n <= keep / period).
// Pure: time comes from the caller. Thread-safety: none (one owner).
#pragma once

#include <chrono>
#include <deque>
#include <optional>

#include <Eigen/Core>

#include "cadre/bridge/role_behaviour.hpp"

namespace cadre::bridge {

class PoseHistory {
 public:
  explicit PoseHistory(std::chrono::milliseconds keep = std::chrono::milliseconds{3000}) : keep_(keep) {}

  // A pose (x m, y m, theta rad, world frame) measured at t. False (ignored) when t is older than
  // the newest sample.
  bool record(TimePoint t, const Eigen::Vector3d& pose);
  [[nodiscard]] std::optional<Eigen::Vector3d> at(TimePoint t) const;
  [[nodiscard]] std::optional<TimePoint> newest() const;
  [[nodiscard]] std::optional<Eigen::Vector3d> newest_pose() const;
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  void clear() { samples_.clear(); }

 private:
  struct Sample {
    TimePoint t;
    Eigen::Vector3d pose;
  };
  std::chrono::milliseconds keep_;
  std::deque<Sample> samples_;
};

// The pose a fraction s in [0, 1] of the way from a to b (theta along the shorter arc, wrapped).
[[nodiscard]] Eigen::Vector3d interpolate_pose(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double s);

}  // namespace cadre::bridge
