#include "cadre/camera/health.hpp"

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace cadre::camera {

CameraHealth::CameraHealth(HealthOptions options) : options_(options) {
  CADRE_EXPECTS(options_.window > 0);
  CADRE_EXPECTS(options_.dead_after > options_.stale_after);
}

void CameraHealth::remember(Read read) {
  reads_.push_back(read);
  while (reads_.size() > options_.window) reads_.pop_front();
}

void CameraHealth::observe(const Frame& frame) {
  CADRE_EXPECTS(!last_new_frame_ || frame.stamp >= *last_new_frame_);
  if (frame.image.empty()) {
    observe_error(frame.stamp);
    return;
  }
  cv::Mat grey;
  if (frame.image.channels() == 3) {
    cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  } else if (frame.image.channels() == 4) {
    cv::cvtColor(frame.image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = frame.image.clone();
  }
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(grey, mean, stddev);
  const bool black = mean[0] <= options_.black_mean_max && stddev[0] <= options_.black_stddev_max;

  bool is_new = previous_grey_.empty() || previous_grey_.size() != grey.size() ||
                previous_grey_.type() != grey.type();
  if (!is_new) {
    const double diff = cv::norm(grey, previous_grey_, cv::NORM_L1) / static_cast<double>(grey.total());
    is_new = diff > options_.same_frame_diff_max;
  }
  if (is_new) last_new_frame_ = frame.stamp;
  previous_grey_ = std::move(grey);
  remember({.black = black, .error = false});
}

void CameraHealth::observe_error(std::chrono::nanoseconds /*now*/) { remember({.black = false, .error = true}); }

HealthReport CameraHealth::report(std::chrono::nanoseconds now) const {
  HealthReport r;
  const auto n = static_cast<double>(reads_.size());
  if (n > 0) {
    const auto blacks = std::ranges::count_if(reads_, [](const Read& x) { return x.black; });
    const auto errors = std::ranges::count_if(reads_, [](const Read& x) { return x.error; });
    r.black_fraction = static_cast<double>(blacks) / n;
    r.error_fraction = static_cast<double>(errors) / n;
  }
  std::vector<std::string> why;
  if (!last_new_frame_) {
    r.freshness = 0.0;
    why.emplace_back("no frame yet");
  } else {
    const auto since = std::max(now - *last_new_frame_, std::chrono::nanoseconds{0});
    r.since_new_frame = since;
    const auto stale = std::chrono::duration_cast<std::chrono::nanoseconds>(options_.stale_after);
    const auto dead = std::chrono::duration_cast<std::chrono::nanoseconds>(options_.dead_after);
    if (since <= stale) {
      r.freshness = 1.0;
    } else if (since >= dead) {
      r.freshness = 0.0;
    } else {
      r.freshness = 1.0 - static_cast<double>((since - stale).count()) / static_cast<double>((dead - stale).count());
    }
    if (since > stale) {
      why.push_back(fmt::format("no new frame for {} ms (stalled or frozen)",
                                std::chrono::duration_cast<std::chrono::milliseconds>(since).count()));
    }
  }
  if (r.black_fraction > 0.0) why.push_back(fmt::format("{:.0f}% of recent frames black", 100.0 * r.black_fraction));
  if (r.error_fraction > 0.0) {
    why.push_back(fmt::format("{:.0f}% of recent reads unreadable", 100.0 * r.error_fraction));
  }
  r.score = std::clamp(r.freshness * (1.0 - r.black_fraction) * (1.0 - r.error_fraction), 0.0, 1.0);
  if (why.empty()) {
    r.reason = "ok";
  } else {
    r.reason = why.front();
    for (std::size_t i = 1; i < why.size(); ++i) r.reason += "; " + why[i];
  }
  return r;
}

}  // namespace cadre::camera
