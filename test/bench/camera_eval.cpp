// camera_eval: precision, recall, bearing and range errors and per-frame time of the
// suspicious-object detector over seeded synthetic frames (robot_bridge/drivers/camera/README.md
// has the numbers). A measurement tool, not a pass/fail test.
//
//   camera_eval [--frames N] [--seed S] [--dump DIR]
//     --dump writes the first 5 frames and the first 40 with a miss or a false alarm as PNG, with
//     the detections (green) and the targets' visible boxes (blue) drawn, for a look by eye.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cadre/camera/detector.hpp"
#include "cadre/camera/intrinsics.hpp"
#include "cadre/camera_sim/renderer.hpp"
#include "cadre/camera_sim/scenario.hpp"

namespace cam = cadre::camera;
namespace sim = cadre::camera_sim;

int main(int argc, char** argv) {
  int frames = 1000;
  std::uint64_t seed = 1;
  std::string dump;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--dump" && i + 1 < argc) {
      dump = argv[++i];
    } else {
      fmt::print(stderr, "usage: camera_eval [--frames N] [--seed S] [--dump DIR]\n");
      return 2;
    }
  }
  if (frames <= 0) {
    fmt::print(stderr, "camera_eval: --frames must be positive\n");
    return 2;
  }
  // One OpenCV thread: the number a robot's one camera thread sees, and steadier under load.
  cv::setNumThreads(1);
  const auto k = cam::CameraIntrinsics::from_hfov(640, 480, cam::deg_to_rad(60.0));
  auto detector = cam::SuspiciousObjectDetector::create(*k);
  if (!k || !detector) {
    fmt::print(stderr, "camera_eval: bad camera or detector configuration\n");
    return 2;
  }
  const sim::CameraRenderer renderer(*k, sim::CameraMount{});
  if (!dump.empty()) std::filesystem::create_directories(dump);

  int tp = 0, fp = 0, fn = 0, dont_care = 0, empty_frames = 0, empty_frames_with_fp = 0;
  int dumped_wrong = 0;
  std::vector<double> bearing_deg, range_pct, range_signed_pct, time_ms;
  for (int n = 0; n < frames; ++n) {
    const std::uint64_t s = seed * std::uint64_t{1000003} + static_cast<std::uint64_t>(n);
    const sim::Scenario scene = sim::make_scenario(s);
    const sim::RenderedFrame f = renderer.render(scene.pose, scene.objects, scene.render, s);
    const auto t0 = std::chrono::steady_clock::now();
    auto found = detector->detect(f.bgr);
    const auto t1 = std::chrono::steady_clock::now();
    if (!found) {
      fmt::print(stderr, "camera_eval: frame {}: {}\n", n, found.error().message);
      return 1;
    }
    time_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    const sim::FrameScore score = sim::score_frame(*found, f.objects);
    tp += score.true_positives;
    fp += score.false_positives;
    fn += score.false_negatives;
    dont_care += score.dont_care_hits;
    const bool has_target = std::ranges::any_of(f.objects, [](const sim::RenderedObject& o) { return o.suspicious; });
    if (!has_target) {
      ++empty_frames;
      if (score.false_positives > 0) ++empty_frames_with_fp;
    }
    for (const sim::MatchedPair& m : score.matches) {
      bearing_deg.push_back(std::abs(cam::rad_to_deg(m.bearing_error_rad)));
      range_pct.push_back(100.0 * std::abs(m.range_error_rel));
      range_signed_pct.push_back(100.0 * m.range_error_rel);
    }
    const bool wrong = score.false_positives > 0 || score.false_negatives > 0;
    if (!dump.empty() && (n < 5 || (wrong && dumped_wrong++ < 40))) {
      cv::Mat shown = f.bgr.clone();
      for (const auto& o : f.objects) {
        if (o.suspicious && !o.visible_box.empty()) cv::rectangle(shown, o.visible_box, cv::Scalar(255, 0, 0), 1);
      }
      for (const auto& d : *found) cv::rectangle(shown, d.box, cv::Scalar(0, 255, 0), 1);
      cv::imwrite(fmt::format("{}/frame_{:03d}_tp{}_fp{}_fn{}.png", dump, n, score.true_positives,
                              score.false_positives, score.false_negatives),
                  shown);
    }
  }
  const double precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 1.0;
  const double recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 1.0;
  fmt::print("frames {} (seed {}), {} without any suspicious object in view\n", frames, seed, empty_frames);
  fmt::print("targets counted {}, found {}, missed {}; false positives {} ({} in frames without a target); "
             "don't-care hits {}\n",
             tp + fn, tp, fn, fp, empty_frames_with_fp, dont_care);
  fmt::print("precision {:.3f}  recall {:.3f}\n", precision, recall);
  auto line = [](std::string_view name, std::vector<double> v, std::string_view unit) {
    fmt::print("{:<22} p50 {:7.3f}  p90 {:7.3f}  p99 {:7.3f}  max {:7.3f} {}\n", name, sim::percentile(v, 50),
               sim::percentile(v, 90), sim::percentile(v, 99), sim::percentile(v, 100), unit);
  };
  line("|bearing error|", bearing_deg, "deg");
  line("|range error|", range_pct, "% of range");
  line("range error, signed", range_signed_pct, "% (+ is too far)");
  line("detector time", time_ms, "ms per 640x480 frame");
  return 0;
}
