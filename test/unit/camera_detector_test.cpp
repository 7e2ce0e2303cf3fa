// The suspicious-object detector on rendered frames: geometry (bearing sign and magnitude,
// range), rejections (empty scenes, inert objects, blackout, bad input) and measured precision
// and recall on a small seeded set.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/camera/detector.hpp"
#include "cadre/camera/intrinsics.hpp"
#include "cadre/camera_sim/renderer.hpp"
#include "cadre/camera_sim/scenario.hpp"

using namespace cadre::camera;
using namespace cadre::camera_sim;

namespace {

CameraIntrinsics camera() { return *CameraIntrinsics::from_hfov(640, 480, deg_to_rad(60.0)); }

WorldObject target_at(double x, double y) {
  return WorldObject{.id = 1, .position = {x, y}, .shape = Shape::kBox, .suspicious = true};
}

// Renders `world` seen from `pose` with light noise and runs the detector.
std::vector<Detection> detect(const std::vector<WorldObject>& world, const Pose2D& pose = {},
                              RenderOptions options = {}, std::uint64_t seed = 5) {
  const CameraRenderer renderer(camera(), CameraMount{});
  const RenderedFrame f = renderer.render(pose, world, options, seed);
  auto detector = SuspiciousObjectDetector::create(camera());
  EXPECT_TRUE(detector);
  auto found = detector->detect(f.bgr);
  EXPECT_TRUE(found) << found.error().message;
  return found ? *found : std::vector<Detection>{};
}

}  // namespace

TEST(CameraIntrinsics, FromHfovRoundTripsTheFieldOfView) {
  auto k = CameraIntrinsics::from_hfov(640, 480, deg_to_rad(60.0));
  ASSERT_TRUE(k);
  EXPECT_NEAR(k->hfov(), deg_to_rad(60.0), 1e-12);
  EXPECT_NEAR(k->fx, 320.0 / std::tan(deg_to_rad(30.0)), 1e-9);
  EXPECT_NEAR(k->bearing_of(0.0), deg_to_rad(30.0), 1e-12);     // left edge: +30 degrees
  EXPECT_NEAR(k->bearing_of(640.0), deg_to_rad(-30.0), 1e-12);  // right edge: -30 degrees
  EXPECT_NEAR(k->bearing_of(k->column_of(0.2)), 0.2, 1e-12);
}

TEST(CameraIntrinsics, RejectsImpossibleFieldsOfView) {
  EXPECT_FALSE(CameraIntrinsics::from_hfov(640, 480, 0.0));
  EXPECT_FALSE(CameraIntrinsics::from_hfov(640, 480, 4.0));
  EXPECT_FALSE(CameraIntrinsics::from_hfov(0, 480, 1.0));
}

TEST(SuspiciousObjectDetector, TargetStraightAheadHasZeroBearingAndItsRange) {
  const auto found = detect({target_at(4.0, 0.0)});
  ASSERT_EQ(found.size(), 1U);
  EXPECT_NEAR(rad_to_deg(found[0].bearing_rad), 0.0, 0.2);
  EXPECT_NEAR(found[0].range_m, 4.0, 4.0 * 0.03);
  EXPECT_GT(found[0].confidence, 0.7);
  EXPECT_FALSE(found[0].truncated);
}

TEST(SuspiciousObjectDetector, TargetToTheLeftHasPositiveBearing) {
  const auto found = detect({target_at(4.0, 1.0)});
  ASSERT_EQ(found.size(), 1U);
  EXPECT_NEAR(found[0].bearing_rad, std::atan2(1.0, 4.0), deg_to_rad(0.3));
  EXPECT_NEAR(found[0].range_m, std::hypot(4.0, 1.0), std::hypot(4.0, 1.0) * 0.03);
}

TEST(SuspiciousObjectDetector, TargetToTheRightHasNegativeBearing) {
  const auto found = detect({target_at(4.0, -1.5)});
  ASSERT_EQ(found.size(), 1U);
  EXPECT_NEAR(found[0].bearing_rad, std::atan2(-1.5, 4.0), deg_to_rad(0.3));
}

TEST(SuspiciousObjectDetector, RangeHoldsFromNearToFar) {
  for (const double range : {2.0, 3.5, 5.0, 7.0, 9.0}) {
    const auto found = detect({target_at(range, 0.3)});
    ASSERT_EQ(found.size(), 1U) << "range " << range;
    EXPECT_NEAR(found[0].range_m, std::hypot(range, 0.3), range * 0.05) << "range " << range;
  }
}

TEST(SuspiciousObjectDetector, BearingIsRelativeToTheRobotsHeading) {
  // Robot at (10, 5) facing +y (90 degrees); the target 4 m ahead and 1 m to its left.
  const Pose2D pose{{10.0, 5.0}, deg_to_rad(90.0)};
  const auto found = detect({target_at(9.0, 9.0)}, pose);
  ASSERT_EQ(found.size(), 1U);
  EXPECT_NEAR(found[0].bearing_rad, std::atan2(1.0, 4.0), deg_to_rad(0.3));
}

TEST(SuspiciousObjectDetector, TwoTargetsSideBySideAreBothFound) {
  const auto found = detect({target_at(5.0, 0.8), WorldObject{.id = 2, .position = {5.0, -0.8}, .suspicious = true}});
  ASSERT_EQ(found.size(), 2U);
  EXPECT_LT(std::min(found[0].bearing_rad, found[1].bearing_rad), 0.0);  // one right
  EXPECT_GT(std::max(found[0].bearing_rad, found[1].bearing_rad), 0.0);  // one left
}

TEST(SuspiciousObjectDetector, EmptySceneWithClutterGivesNoDetection) {
  RenderOptions options;
  options.clutter_items = 40;
  options.noise_stddev = 8.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    EXPECT_TRUE(detect({}, {}, options, seed).empty()) << "seed " << seed;
  }
}

TEST(SuspiciousObjectDetector, InertObjectsOfTheTargetColourButAnotherShapeAreIgnored) {
  const std::vector<WorldObject> world = {
      {.id = 1, .position = {4.0, 1.0}, .width_m = 0.25, .height_m = 0.25, .shape = Shape::kBall},
      {.id = 2, .position = {5.0, -1.0}, .width_m = 0.30, .height_m = 0.45, .shape = Shape::kCone},
      {.id = 3, .position = {6.0, 0.0}, .width_m = 0.08, .height_m = 0.60, .shape = Shape::kPost},
  };
  EXPECT_TRUE(detect(world).empty());
}

TEST(SuspiciousObjectDetector, BoxesOfOtherColoursAreIgnored) {
  const std::vector<WorldObject> world = {
      {.id = 1, .position = {4.0, 1.0}, .bgr = cv::Scalar(200, 80, 30)},   // blue
      {.id = 2, .position = {4.0, -1.0}, .bgr = cv::Scalar(40, 30, 200)},  // red
      {.id = 3, .position = {5.0, 0.0}, .bgr = cv::Scalar(20, 210, 235)},  // yellow
  };
  EXPECT_TRUE(detect(world).empty());
}

TEST(SuspiciousObjectDetector, BlackoutGivesNoDetection) {
  RenderOptions options;
  options.blackout = true;
  EXPECT_TRUE(detect({target_at(4.0, 0.0)}, {}, options).empty());
}

TEST(SuspiciousObjectDetector, RejectsFramesOfTheWrongSizeOrType) {
  auto detector = SuspiciousObjectDetector::create(camera());
  ASSERT_TRUE(detector);
  auto wrong_size = detector->detect(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)));
  ASSERT_FALSE(wrong_size);
  EXPECT_EQ(wrong_size.error().code, cadre::ErrorCode::kInvalidInput);
  auto wrong_type = detector->detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar::all(0)));
  ASSERT_FALSE(wrong_type);
  EXPECT_EQ(wrong_type.error().code, cadre::ErrorCode::kInvalidInput);
}

TEST(SuspiciousObjectDetector, RejectsImpossibleOptions) {
  DetectorOptions o;
  o.target.height_m = 0.0;
  EXPECT_FALSE(SuspiciousObjectDetector::create(camera(), o));
  o = {};
  o.target.hue_min = 30;
  o.target.hue_max = 10;
  EXPECT_FALSE(SuspiciousObjectDetector::create(camera(), o));
  o = {};
  o.aspect_tolerance = 1.0;
  EXPECT_FALSE(SuspiciousObjectDetector::create(camera(), o));
}

// This set (seeds 7000000..7000149) measured precision 0.961 and recall 0.969 (129 targets);
// the thresholds leave room for a few frames' worth of change, so a regression fails and a
// harmless retune does not. The 1000-frame numbers are in the camera README.
TEST(SuspiciousObjectDetector, PrecisionAndRecallOnASeededSyntheticSet) {
  const CameraRenderer renderer(camera(), CameraMount{});
  auto detector = SuspiciousObjectDetector::create(camera());
  ASSERT_TRUE(detector);
  int tp = 0, fp = 0, fn = 0;
  std::vector<double> bearing_deg, range_rel;
  for (std::uint64_t n = 0; n < 150; ++n) {
    const std::uint64_t seed = 7'000'000 + n;
    const Scenario s = make_scenario(seed);
    const RenderedFrame f = renderer.render(s.pose, s.objects, s.render, seed);
    auto found = detector->detect(f.bgr);
    ASSERT_TRUE(found);
    const FrameScore score = score_frame(*found, f.objects);
    tp += score.true_positives;
    fp += score.false_positives;
    fn += score.false_negatives;
    for (const MatchedPair& m : score.matches) {
      bearing_deg.push_back(std::abs(rad_to_deg(m.bearing_error_rad)));
      range_rel.push_back(std::abs(m.range_error_rel));
    }
  }
  ASSERT_GT(tp + fn, 100);
  const double precision = static_cast<double>(tp) / (tp + fp);
  const double recall = static_cast<double>(tp) / (tp + fn);
  RecordProperty("precision", std::to_string(precision));
  RecordProperty("recall", std::to_string(recall));
  EXPECT_GE(precision, 0.92) << "tp " << tp << " fp " << fp;
  EXPECT_GE(recall, 0.92) << "tp " << tp << " fn " << fn;
  EXPECT_LE(percentile(bearing_deg, 90), 0.2);
  EXPECT_LE(percentile(bearing_deg, 100), 2.0);
  EXPECT_LE(percentile(range_rel, 90), 0.05);
}
