// CameraHealth: how far the camera can be trusted, as a score in [0, 1] from recent reads.
// The score becomes the possesses value of the "SuspiciousObjectDetection" capability.
//
//   CameraHealth health;
//   auto r = source->next();
//   if (r && r->has_value()) health.observe(**r); else if (!r) health.observe_error(now);
//   double possesses = health.report(now).score;
//
// score = freshness * (1 - black_fraction) * (1 - error_fraction), where
//   - freshness is 1 while a *new* frame (one that differs from the previous one) arrived within
//     stale_after, falls linearly to 0 at dead_after, and is 0 before the first frame. A camera
//     that stops delivering and one that delivers the same frame again and again (a frozen
//     driver buffer) both go stale: real sensors never repeat a frame bit for bit, because of
//     their noise; a noise-free renderer must add some to look alive.
//   - black_fraction is the share of the last `window` reads whose frame is black (grey mean and
//     spread both tiny: lens cap, blackout, dead sensor);
//   - error_fraction is the share of the last `window` reads that failed (unreadable frames).
// Deterministic: time is the caller's (Frame::stamp and the `now` arguments). O(pixels) per
// frame (one grey conversion and one difference). Thread-safety: one thread.
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "cadre/camera/frame_source.hpp"

namespace cadre::camera {

struct HealthOptions {
  std::size_t window = 15;                      // reads remembered for the black and error shares
  double black_mean_max = 12.0;                 // grey mean (0..255) at or below ...
  double black_stddev_max = 8.0;                // ... with spread at or below: a black frame
  double same_frame_diff_max = 0.05;            // mean |grey difference| at or below: the same frame
  std::chrono::milliseconds stale_after{500};   // no new frame for longer: freshness starts to fall
  std::chrono::milliseconds dead_after{2000};   // ... and is 0 from here; dead_after > stale_after
};

struct HealthReport {
  double score = 0.0;             // [0, 1]
  double freshness = 0.0;         // [0, 1]
  double black_fraction = 0.0;    // [0, 1]
  double error_fraction = 0.0;    // [0, 1]
  std::optional<std::chrono::nanoseconds> since_new_frame;  // empty before the first frame
  std::string reason;             // "ok", or what lowers the score
};

class CameraHealth {
 public:
  explicit CameraHealth(HealthOptions options = {});

  // A frame was read; its stamp is "now". Stamps must not go backwards.
  void observe(const Frame& frame);
  // A read failed at `now`.
  void observe_error(std::chrono::nanoseconds now);

  [[nodiscard]] HealthReport report(std::chrono::nanoseconds now) const;

 private:
  struct Read {
    bool black = false;
    bool error = false;
  };
  void remember(Read read);

  HealthOptions options_;
  std::deque<Read> reads_;
  cv::Mat previous_grey_;
  std::optional<std::chrono::nanoseconds> last_new_frame_;
};

}  // namespace cadre::camera
