// Camera detections confirmed over several frames before a patroller reports them, and object ids
// unique to one run of one robot's bridge.
//
//   DetectionConfirmer c{ConfirmParams{.window = 5, .min_hits = 3, .gate_m = 0.5}};
//   for (const auto& frame : frames) {                       // world positions seen in one frame
//     for (const ConfirmedDetection& d : c.frame(frame)) report(d.mean, d.sigma_m);
//   }
//   ObjectIds ids{ObjectIds::run_prefix("patroller-1", utc_ms_at_start)};   // "patroller-1.1766000000000"
//   ObjectIds same = ids;                                    // copies share the counter
//   ids.next();  // "patroller-1.1766000000000-1"; same.next(): "...-2"
//
// Confirmation: each frame's positions are associated (nearest first, one position per track per
// frame) with the tracks whose mean lies within gate_m; the rest start new tracks. A track keeps the
// positions of the last `window` frames (frames in which it was not seen count as misses); when it
// holds positions from min_hits of them it is confirmed, once, with the mean of those positions and
// their uncertainty: the sample covariance (metres squared), sigma_m = the standard deviation along
// its major axis (the square root of its larger eigenvalue), spread_m = the root mean square
// distance from the mean, max_dev_m the farthest. A track seen in no
// frame of the window is forgotten (a later sighting starts a new track: the caller keeps what it
// reported). Thread-safety: none (one owner); ObjectIds copies share one counter and must stay on
// one thread.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace cadre::bridge {

struct ConfirmParams {
  int window = 5;        // frames considered
  int min_hits = 3;      // frames of the window a track must be seen in (1: report at once)
  double gate_m = 0.5;   // a position within this of a track's mean is that track
};

struct ConfirmedDetection {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  // of the confirming positions (n - 1), m^2
  double sigma_m = 0.0;     // standard deviation along the covariance's major axis
  double spread_m = 0.0;    // root mean square distance of the confirming positions from the mean
  double max_dev_m = 0.0;   // the farthest of them from the mean
  int hits = 0;             // frames of the window it was seen in
  int window = 0;           // frames in the window so far (<= ConfirmParams::window)
};

class DetectionConfirmer {
 public:
  explicit DetectionConfirmer(ConfirmParams params = {});
  // One camera frame (possibly without detections: a miss for every track). Returns the tracks
  // this frame confirmed.
  [[nodiscard]] std::vector<ConfirmedDetection> frame(const std::vector<Eigen::Vector2d>& positions);
  void clear();
  [[nodiscard]] std::size_t tracks() const { return tracks_.size(); }
  [[nodiscard]] const ConfirmParams& params() const { return params_; }

 private:
  struct Seen {
    std::uint64_t frame = 0;
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
  };
  struct Track {
    std::deque<Seen> seen;
    bool confirmed = false;
    [[nodiscard]] Eigen::Vector2d mean() const;
  };
  ConfirmParams params_;
  std::uint64_t frames_ = 0;
  std::vector<Track> tracks_;
};

// "<prefix>-<n>", n = 1, 2, ...: one counter for every role instance made with copies of it, so
// two patrol goals of one bridge never name two objects alike; the prefix makes them unique
// across robots and restarts: run_prefix gives "<agent id>.<start time, UTC ms>", which parses
// back from the right (the counter after the last '-', the time after the last '.'), so two
// (robot, start) pairs never give one id. Assumes a robot's bridge never starts twice in one
// millisecond of the UTC clock (a clock stepped back by more than the time between two starts
// could repeat one; the service's table renames every new object object-N anyway).
class ObjectIds {
 public:
  explicit ObjectIds(std::string prefix);
  [[nodiscard]] static std::string run_prefix(std::string_view agent_id, std::int64_t start_utc_ms);
  [[nodiscard]] std::string next();
  [[nodiscard]] const std::string& prefix() const { return prefix_; }

 private:
  std::string prefix_;
  std::shared_ptr<std::uint64_t> next_;
};

}  // namespace cadre::bridge
