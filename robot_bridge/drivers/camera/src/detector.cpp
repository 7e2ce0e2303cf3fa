#include "cadre/camera/detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "opencv_error.hpp"

namespace cadre::camera {
namespace {

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

constexpr int kMarginPx = 3;            // background columns/rows either side of a blob's profile
constexpr double kMinContrast = 30.0;   // R - B levels between target and background for refinement

// The target's contrast channel, R - B, is linear in how much of a pixel the (orange) target
// covers, whatever the blur, so summing the normalised profile across an edge measures the
// extent to a fraction of a pixel. The binary mask cannot: a blurred or anti-aliased edge pixel
// enters it once it is about a third covered, which adds about a pixel to every blob (an 11%
// range bias at every distance, measured on rendered frames before this refinement).
// `along_x`: measure the width (profile across columns over the box's central rows), else the
// height. Returns the mask extent when the profile would leave the image or the contrast is low.
double refined_extent(const cv::Mat& bgr, const cv::Rect& box, bool along_x) {
  const int extent = along_x ? box.width : box.height;
  const cv::Rect window = along_x ? cv::Rect(box.x - kMarginPx, box.y + box.height / 4, box.width + 2 * kMarginPx,
                                             std::max(1, box.height / 2))
                                  : cv::Rect(box.x + box.width / 4, box.y - kMarginPx, std::max(1, box.width / 2),
                                             box.height + 2 * kMarginPx);
  if ((window & cv::Rect(0, 0, bgr.cols, bgr.rows)) != window) return extent;
  cv::Mat roi;
  bgr(window).convertTo(roi, CV_32FC3);
  cv::Mat channels[3];
  cv::split(roi, channels);
  const cv::Mat contrast = channels[2] - channels[0];
  cv::Mat profile_mat;
  cv::reduce(contrast, profile_mat, along_x ? 0 : 1, cv::REDUCE_AVG, CV_32F);
  std::vector<double> profile;
  profile.reserve(profile_mat.total());
  for (std::size_t i = 0; i < profile_mat.total(); ++i) profile.push_back(profile_mat.at<float>(static_cast<int>(i)));
  const std::size_t n = profile.size();
  const auto m = static_cast<std::size_t>(kMarginPx);
  std::vector<double> inner(profile.begin() + static_cast<std::ptrdiff_t>(m + static_cast<std::size_t>(extent) / 4),
                            profile.end() - static_cast<std::ptrdiff_t>(m + static_cast<std::size_t>(extent) / 4));
  if (inner.empty()) return extent;
  std::ranges::nth_element(inner, inner.begin() + static_cast<std::ptrdiff_t>(inner.size() / 2));
  const double fg = inner[inner.size() / 2];
  const double bg_low = 0.5 * (profile[0] + profile[1]);
  const double bg_high = 0.5 * (profile[n - 1] + profile[n - 2]);
  if (fg - bg_low < kMinContrast || fg - bg_high < kMinContrast) return extent;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double bg = i < n / 2 ? bg_low : bg_high;
    sum += (profile[i] - bg) / (fg - bg);
  }
  // Noise or a neighbour can push the sum off; never move more than a pixel and a half per side.
  return std::clamp(sum, extent - 3.0, static_cast<double>(extent));
}

// Candidate: one blob (or a piece of one) of the mask.
struct Candidate {
  cv::Rect box;                 // frame coordinates
  double area = 0.0;            // mask pixels
  cv::Mat mask;                 // box-sized, non-zero on the blob
};

// The share of the blob's rows (or columns) whose end lies within 1 px of the box's side, for
// the sides the image border does not cut; the smallest over those sides. A box face scores
// about 1; a trapezoid (a slice of a cone) or a disc much less.
double side_straightness(const cv::Mat& mask, bool check_left_right, bool check_top_bottom) {
  const int rows = mask.rows;
  const int cols = mask.cols;
  int left_ok = 0, right_ok = 0, top_ok = 0, bottom_ok = 0, rows_seen = 0, cols_seen = 0;
  std::vector<int> top(static_cast<std::size_t>(cols), -1);
  std::vector<int> bottom(static_cast<std::size_t>(cols), -1);
  for (int r = 0; r < rows; ++r) {
    const auto* row = mask.ptr<std::uint8_t>(r);
    int first = -1;
    int last = -1;
    for (int c = 0; c < cols; ++c) {
      if (row[c] == 0) continue;
      if (first < 0) first = c;
      last = c;
      const auto at = static_cast<std::size_t>(c);
      if (top[at] < 0) top[at] = r;
      bottom[at] = r;
    }
    if (first < 0) continue;
    ++rows_seen;
    if (first <= 1) ++left_ok;
    if (last >= cols - 2) ++right_ok;
  }
  for (int c = 0; c < cols; ++c) {
    const auto at = static_cast<std::size_t>(c);
    if (top[at] < 0) continue;
    ++cols_seen;
    if (top[at] <= 1) ++top_ok;
    if (bottom[at] >= rows - 2) ++bottom_ok;
  }
  double worst = 1.0;
  if (check_left_right && rows_seen > 0) {
    worst = std::min({worst, static_cast<double>(left_ok) / rows_seen, static_cast<double>(right_ok) / rows_seen});
  }
  if (check_top_bottom && cols_seen > 0) {
    worst = std::min({worst, static_cast<double>(top_ok) / cols_seen, static_cast<double>(bottom_ok) / cols_seen});
  }
  return worst;
}

std::optional<Detection> evaluate(const cv::Mat& bgr, const Candidate& c, const CameraIntrinsics& k,
                                  const DetectorOptions& o) {
  if (c.area < o.min_area_px || c.box.area() <= 0) return std::nullopt;
  // Objects stand upright, so their faces are axis-aligned rectangles: the share of the bounding
  // box the blob fills is 1 for a box face, pi/4 for a ball, 1/2 for a cone.
  const double rectangularity = c.area / static_cast<double>(c.box.area());
  if (rectangularity < o.min_rectangularity) return std::nullopt;

  const TargetSpec& t = o.target;
  const cv::Rect& box = c.box;
  const bool cut_left_right = box.x <= 0 || box.x + box.width >= bgr.cols;
  const bool cut_top_bottom = box.y <= 0 || box.y + box.height >= bgr.rows;
  if (cut_left_right && cut_top_bottom) return std::nullopt;  // a corner: neither dimension is whole
  // A border cuts one side; which side does not matter here, the other three are checked only
  // where both sides of that pair are whole.
  const double straightness = side_straightness(c.mask, !cut_left_right, !cut_top_bottom);
  if (straightness < o.min_straightness) return std::nullopt;
  const double w = cut_left_right ? box.width : refined_extent(bgr, box, /*along_x=*/true);
  const double h = cut_top_bottom ? box.height : refined_extent(bgr, box, /*along_x=*/false);
  const double log_ratio = std::log((w / h) / (t.width_m / t.height_m));
  // A border cuts one dimension short, so the aspect may only err in that direction.
  double aspect_error = std::abs(log_ratio);
  if (cut_left_right && log_ratio < 0.0) aspect_error = 0.0;
  if (cut_top_bottom && log_ratio > 0.0) aspect_error = 0.0;
  const double log_tol = std::log(o.aspect_tolerance);
  if (aspect_error > log_tol) return std::nullopt;

  Detection d;
  d.box = box;
  d.truncated = cut_left_right || cut_top_bottom;
  const double z_from_h = k.depth_from_height(t.height_m, h);
  const double z_from_w = k.depth_from_width(t.width_m, w);
  d.depth_m = cut_left_right ? z_from_h : cut_top_bottom ? z_from_w : 0.5 * (z_from_h + z_from_w);

  // Ground contact: an object of the target's size standing on the ground at depth Z has its
  // bottom edge fy * camera_height / Z below the horizon. Something of another size (a post
  // cut by the border, a far sign) or off the ground does not.
  if (o.camera_height_m > 0.0 && !cut_top_bottom) {
    const double below_horizon = static_cast<double>(box.y + box.height) - k.cy;
    if (below_horizon <= 0.0) return std::nullopt;
    const double z_ground = k.fy * o.camera_height_m / below_horizon;
    if (std::abs(std::log(d.depth_m / z_ground)) > std::log(o.ground_tolerance)) return std::nullopt;
  }
  d.bearing_rad = k.bearing_of(static_cast<double>(box.x) + static_cast<double>(box.width) / 2.0);
  d.range_m = d.depth_m / std::cos(d.bearing_rad);

  const double rect_score = clamp01((rectangularity - o.min_rectangularity) / (1.0 - o.min_rectangularity)) *
                            clamp01((straightness - o.min_straightness) / (1.0 - o.min_straightness));
  const double aspect_score = clamp01(1.0 - aspect_error / log_tol);
  const double size_score = clamp01(c.area / (4.0 * o.min_area_px));
  d.confidence = clamp01(0.4 * rect_score + 0.4 * aspect_score + 0.2 * size_score) * (d.truncated ? 0.7 : 1.0);
  if (d.confidence < o.min_confidence) return std::nullopt;
  return d;
}

// Splits a blob where its outline jumps: by columns, where a column's top or bottom row moves by
// more than 2 px from the previous column's (objects side by side, or a post behind a box); by
// rows, where a row's left or right end moves (a post sticking out above a box). Returns the
// pieces' column (or row) ranges in `blob` coordinates.
std::vector<cv::Range> split_ranges(const cv::Mat& blob, bool by_columns) {
  const int n = by_columns ? blob.cols : blob.rows;
  // Extent [lo, hi) of the blob across each column (or row); lo = -1 when it has no pixel.
  std::vector<int> lo(static_cast<std::size_t>(n), -1);
  std::vector<int> hi(static_cast<std::size_t>(n), -1);
  for (int r = 0; r < blob.rows; ++r) {
    const auto* row = blob.ptr<std::uint8_t>(r);
    for (int c = 0; c < blob.cols; ++c) {
      if (row[c] == 0) continue;
      const auto i = static_cast<std::size_t>(by_columns ? c : r);
      const int across = by_columns ? r : c;
      if (lo[i] < 0) lo[i] = across;
      hi[i] = across + 1;
    }
  }
  std::vector<cv::Range> pieces;
  int start = -1;
  for (int i = 0; i <= n; ++i) {
    const auto at = static_cast<std::size_t>(i);
    const bool empty = i == n || lo[at] < 0;
    const bool jump = start >= 0 && (empty || std::abs(lo[at] - lo[at - 1]) > 2 || std::abs(hi[at] - hi[at - 1]) > 2);
    if (jump) {
      if (i - start >= 2) pieces.emplace_back(start, i);
      start = -1;
    }
    if (!empty && start < 0) start = i;
  }
  return pieces;
}

// `blob` holds one connected blob's mask; `offset` is its top-left corner in the frame.
void examine(const cv::Mat& bgr, const cv::Mat& blob, cv::Point offset, int depth, const CameraIntrinsics& k,
             const DetectorOptions& o, std::vector<Detection>& out) {
  cv::Mat nz;
  cv::findNonZero(blob, nz);
  if (nz.empty()) return;
  const cv::Rect local = cv::boundingRect(nz);
  const Candidate whole{local + offset, static_cast<double>(nz.total()), blob(local)};
  if (whole.area < o.min_area_px) return;
  if (auto d = evaluate(bgr, whole, k, o)) {
    out.push_back(*d);
    return;
  }
  if (depth >= 2) return;
  for (const bool by_columns : {true, false}) {
    const std::vector<cv::Range> pieces = split_ranges(blob, by_columns);
    if (pieces.size() < 2) continue;
    const std::size_t before = out.size();
    for (const cv::Range& r : pieces) {
      const cv::Rect piece = by_columns ? cv::Rect(r.start, 0, r.size(), blob.rows) : cv::Rect(0, r.start, blob.cols, r.size());
      examine(bgr, blob(piece), offset + piece.tl(), depth + 1, k, o, out);
    }
    if (out.size() > before) return;
  }
}

std::vector<Detection> run_pipeline(const cv::Mat& bgr, const CameraIntrinsics& k, const DetectorOptions& o) {
  cv::Mat blurred;
  cv::GaussianBlur(bgr, blurred, cv::Size(3, 3), 0.0);
  cv::Mat hsv;
  cv::cvtColor(blurred, hsv, cv::COLOR_BGR2HSV);
  cv::Mat mask;
  const TargetSpec& t = o.target;
  cv::inRange(hsv, cv::Scalar(t.hue_min, t.saturation_min, t.value_min), cv::Scalar(t.hue_max, 255, 255), mask);
  static const cv::Mat kOpen = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  static const cv::Mat kClose = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kOpen);
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, kClose);

  cv::Mat labels;
  cv::Mat stats;
  cv::Mat centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Detection> out;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < o.min_area_px) continue;
    const cv::Rect r(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                     stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const cv::Mat blob = labels(r) == i;
    examine(bgr, blob, r.tl(), 0, k, o, out);
  }
  std::ranges::sort(out, [](const Detection& a, const Detection& b) {
    return std::tuple(-a.confidence, a.box.x, a.box.y) < std::tuple(-b.confidence, b.box.x, b.box.y);
  });
  return out;
}

}  // namespace

Result<SuspiciousObjectDetector> SuspiciousObjectDetector::create(const CameraIntrinsics& intrinsics,
                                                                  const DetectorOptions& options) {
  if (auto ok = intrinsics.validate(); !ok) return std::unexpected(ok.error());
  const TargetSpec& t = options.target;
  if (!(t.width_m > 0.0) || !(t.height_m > 0.0)) {
    return fail(ErrorCode::kInvalidInput, "target size {} x {} m must be positive", t.width_m, t.height_m);
  }
  if (t.hue_min < 0 || t.hue_max > 180 || t.hue_min > t.hue_max) {
    return fail(ErrorCode::kInvalidInput, "hue window [{}, {}] must lie in [0, 180]", t.hue_min, t.hue_max);
  }
  if (t.saturation_min < 0 || t.saturation_min > 255 || t.value_min < 0 || t.value_min > 255) {
    return fail(ErrorCode::kInvalidInput, "saturation_min {} and value_min {} must lie in [0, 255]",
                t.saturation_min, t.value_min);
  }
  if (!(options.min_area_px > 0.0) || !(options.min_rectangularity > 0.0 && options.min_rectangularity < 1.0) ||
      !(options.aspect_tolerance > 1.0) || !(options.min_straightness >= 0.0 && options.min_straightness < 1.0) || !(options.ground_tolerance > 1.0) || options.camera_height_m < 0.0) {
    return fail(ErrorCode::kInvalidInput,
                "need min_area_px > 0 (got {}), min_rectangularity in (0, 1) (got {}), aspect_tolerance > 1 (got {}), "
                "ground_tolerance > 1 (got {}), camera_height_m >= 0 (got {})",
                options.min_area_px, options.min_rectangularity, options.aspect_tolerance, options.ground_tolerance,
                options.camera_height_m);
  }
  return SuspiciousObjectDetector(intrinsics, options);
}

Result<std::vector<Detection>> SuspiciousObjectDetector::detect(const cv::Mat& bgr) const {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    return fail(ErrorCode::kInvalidInput, "detector needs an 8-bit BGR image (got type {}, {} pixels)", bgr.type(),
                bgr.total());
  }
  if (bgr.cols != intrinsics_.width || bgr.rows != intrinsics_.height) {
    return fail(ErrorCode::kInvalidInput, "frame is {}x{} but the intrinsics are for {}x{}", bgr.cols, bgr.rows,
                intrinsics_.width, intrinsics_.height);
  }
  return detail::opencv_call("detecting suspicious objects", [&] { return run_pipeline(bgr, intrinsics_, options_); });
}

}  // namespace cadre::camera
