// Seeded random scenes for measuring the detector, and the scoring of detections against the
// renderer's ground truth. Used by the unit test (a small set) and test/bench/camera_eval (500+).
//
//   Scenario s = make_scenario(seed, ScenarioOptions{});
//   RenderedFrame f = renderer.render(s.pose, s.objects, s.render, seed);
//   FrameScore score = score_frame(detections, f.objects, ScoringOptions{});
//
// A scenario: a random robot pose; with probability 1 - p_empty, 1..max_suspicious orange boxes
// (the target, its colour jittered); 0..max_inert inert objects (orange balls, cones and posts,
// which have the target's colour but not its shape, and boxes of other colours); clutter,
// lighting gain, colour cast, gradient, blur and noise drawn from the given ranges. Objects stand
// at ranges in [min_range_m, max_range_m] and bearings up to the field of view's half-width plus
// a margin, so some are cut by the image border.
// Scoring: a target counts (must be found) when at least `min_visible_fraction` of it is visible
// and its visible area is at least `min_area_px`; a target seen less than that is "don't care"
// (finding it is neither a hit nor a false alarm). A detection matches the unmatched counted or
// don't-care target whose visible box overlaps it most, if IoU >= min_iou (greedy, detections in
// the detector's order). Unmatched detections are false positives; unmatched counted targets
// false negatives. Deterministic. Thread-safety: plain functions.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "cadre/camera/detector.hpp"
#include "cadre/camera_sim/renderer.hpp"

namespace cadre::camera_sim {

struct ScenarioOptions {
  double p_empty = 0.3;            // share of scenes with no suspicious object
  int max_suspicious = 2;
  int max_inert = 4;
  int max_clutter = 30;
  double min_range_m = 1.5;
  double max_range_m = 10.0;
  double bearing_margin_rad = 0.1; // beyond the half field of view
  double hfov_rad = 1.0472;        // the camera's (60 degrees by default)
  double noise_min = 2.0;
  double noise_max = 10.0;
  double gain_min = 0.65;
  double gain_max = 1.3;
  double cast_spread = 0.08;       // each channel gain in [1 - s, 1 + s]
  double gradient_max = 0.3;
  double p_blur = 0.3;             // share of frames blurred (sigma 0.5..1.2)
};

struct Scenario {
  Pose2D pose;
  std::vector<WorldObject> objects;
  RenderOptions render;
};

[[nodiscard]] Scenario make_scenario(std::uint64_t seed, const ScenarioOptions& options = {});

struct ScoringOptions {
  double min_visible_fraction = 0.6;
  double min_area_px = 80.0;
  double min_iou = 0.5;
};

struct MatchedPair {
  double bearing_error_rad = 0.0;    // detection minus truth
  double range_error_rel = 0.0;      // (detection - truth) / truth
};

struct FrameScore {
  int true_positives = 0;
  int false_positives = 0;
  int false_negatives = 0;
  int dont_care_hits = 0;
  std::vector<MatchedPair> matches;  // one per true positive
};

[[nodiscard]] FrameScore score_frame(std::span<const camera::Detection> detections,
                                     std::span<const RenderedObject> truth, const ScoringOptions& options = {});

// Nearest-rank percentile of `values` (p in [0, 100]); 0 for an empty set.
[[nodiscard]] double percentile(std::vector<double> values, double p);

}  // namespace cadre::camera_sim
