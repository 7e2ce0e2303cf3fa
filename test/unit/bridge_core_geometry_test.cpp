// robot_bridge/core geometry: coverage path (covers, stays inside), equal-area division, pure pursuit.
#include <cmath>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/path_follower.hpp"

namespace cadre::bridge {
namespace {

bool inside_or_on(const Polygon& p, const Eigen::Vector2d& q) {
  return contains(p, q) || distance_to_boundary(p, q) < 1e-7;
}

Polygon rectangle() { return {{0, 0}, {20, 0}, {20, 10}, {0, 10}}; }
Polygon triangle() { return {{0, 0}, {10, 0}, {5, 10}}; }
Polygon l_shape() { return {{0, 0}, {12, 0}, {12, 4}, {4, 4}, {4, 12}, {0, 12}}; }
Polygon hexagon() {
  Polygon p;
  for (int i = 0; i < 6; ++i) {
    const double a = 0.3 + i * std::numbers::pi / 3.0;
    p.emplace_back(7.0 * std::cos(a) + 3.0, 5.0 * std::sin(a) - 2.0);
  }
  return p;
}
// A U with a deep notch, clockwise: sweep lines meet it in two pieces.
Polygon u_shape() { return {{0, 0}, {0, 10}, {3, 10}, {3, 3}, {7, 3}, {7, 10}, {10, 10}, {10, 0}}; }

void expect_covers_and_inside(const Polygon& poly, double sweep, const CoverageOptions& options = {}) {
  const Path path = coverage_path(poly, sweep, options);
  ASSERT_GE(path.size(), 2u);
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const auto& q : poly) {
    xmin = std::min(xmin, q.x());
    xmax = std::max(xmax, q.x());
    ymin = std::min(ymin, q.y());
    ymax = std::max(ymax, q.y());
  }
  int sampled = 0;
  for (double x = xmin; x <= xmax; x += 0.1) {
    for (double y = ymin; y <= ymax; y += 0.1) {
      const Eigen::Vector2d q{x, y};
      if (!contains(poly, q)) continue;
      ++sampled;
      ASSERT_LE(distance_to_path(path, q), sweep / 2.0 + 1e-9) << "uncovered point " << x << "," << y;
    }
  }
  EXPECT_GT(sampled, 100);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    for (double t = 0.0; t <= 1.0; t += 0.05) {
      const Eigen::Vector2d q = path[i] + t * (path[i + 1] - path[i]);
      ASSERT_TRUE(inside_or_on(poly, q)) << "path leaves the polygon at " << q.x() << "," << q.y();
    }
  }
}

TEST(CoveragePath, CoversARectangleAndStaysInside) { expect_covers_and_inside(rectangle(), 2.0); }
TEST(CoveragePath, CoversATriangleIncludingItsCorners) { expect_covers_and_inside(triangle(), 1.5); }
TEST(CoveragePath, CoversAConvexHexagon) { expect_covers_and_inside(hexagon(), 2.5); }
TEST(CoveragePath, CoversAConcaveLShapeWithoutCuttingTheCorner) { expect_covers_and_inside(l_shape(), 2.0); }
TEST(CoveragePath, CoversAUShapeWhoseLinesHaveTwoPieces) { expect_covers_and_inside(u_shape(), 1.0); }
TEST(CoveragePath, WidthLargerThanTheAreaStillCovers) { expect_covers_and_inside(rectangle(), 30.0); }

TEST(CoveragePath, SweepLinesAreAtMostTheSweepWidthApart) {
  const Path path = coverage_path(rectangle(), 2.0);
  // Horizontal runs across the rectangle: 10 m high, 2 m sweep -> 5 lines at y = 1, 3, ..., 9.
  int runs = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const auto d = path[i + 1] - path[i];
    if (std::abs(d.y()) < 1e-12 && std::abs(d.x()) > 19.0 && path[i].y() > 0.5 && path[i].y() < 9.5) {
      ++runs;
      EXPECT_NEAR(std::fmod(path[i].y(), 2.0), 1.0, 1e-9);
    }
  }
  EXPECT_EQ(runs, 5);
}

// The patrollers' options (lines along the longer side, no boundary walk where the lines cover):
// the same two guarantees on every shape, and the tall and rotated ones.
constexpr CoverageOptions kPatrol{.along_longer_side = true, .boundary_first = false};
Polygon tall_strip() { return {{10, 0}, {13.333, 0}, {13.333, 30}, {10, 30}}; }   // sim11's strips

TEST(CoveragePath, PatrolOptionsKeepTheGuaranteesOnEveryShape) {
  for (const auto& [name, poly, sweep] : std::vector<std::tuple<std::string, Polygon, double>>{
           {"rectangle", rectangle(), 2.0}, {"triangle", triangle(), 1.5}, {"hexagon", hexagon(), 2.5},
           {"L", l_shape(), 2.0}, {"U", u_shape(), 1.0}, {"wide sweep", rectangle(), 30.0},
           {"tall strip", tall_strip(), 2.0}, {"thin strip", Polygon{{0, 0}, {1.9, 0}, {1.9, 20}, {0, 20}}, 2.0}}) {
    SCOPED_TRACE(name);
    expect_covers_and_inside(poly, sweep, kPatrol);
  }
}

// sim11's 3.33 x 30 m strips: two lines along y, no boundary walk, one turn (the default path
// walks 67 m of boundary, then 15 short lines across: 2.2 times as long, 15 turns).
TEST(CoveragePath, ATallStripIsSweptAlongItsLengthWithoutTheBoundaryWalk) {
  const Path path = coverage_path(tall_strip(), 2.0, kPatrol);
  int long_runs = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const auto d = path[i + 1] - path[i];
    if (std::abs(d.x()) < 1e-9 && std::abs(d.y()) > 29.0) ++long_runs;
  }
  EXPECT_EQ(long_runs, 2);
  EXPECT_LT(path_length(path), 64.0);
  EXPECT_GT(path_length(coverage_path(tall_strip(), 2.0)), 2.0 * path_length(path));
  // It starts at a line's end, on the strip's short side, not at the polygon's first vertex.
  EXPECT_TRUE(std::abs(path.front().y()) < 1e-9 || std::abs(path.front().y() - 30.0) < 1e-9) << path.front().y();
  EXPECT_GT(path.front().x(), 10.5);
}

TEST(CoveragePath, ATriangleKeepsItsBoundaryWalkWhereTheLinesLeaveCornersOut) {
  // The lines alone leave the corners farther than half a sweep away: the walk stays (the path
  // starts at the first vertex, as the default one does).
  const Path path = coverage_path(triangle(), 1.5, kPatrol);
  EXPECT_EQ(path.front(), triangle().front());
}

TEST(CoveragePath, DegeneratePolygonGivesNoPath) {
  EXPECT_TRUE(coverage_path(Polygon{{0, 0}, {1, 1}, {2, 2}}, 1.0).empty());
}

void expect_equal_tiling(const Polygon& poly, std::size_t n) {
  const auto pieces = divide_vertical(poly, n);
  ASSERT_EQ(pieces.size(), n);
  double sum = 0.0;
  for (const auto& p : pieces) {
    EXPECT_NEAR(area(p), area(poly) / static_cast<double>(n), 1e-6 * area(poly));
    sum += area(p);
  }
  EXPECT_NEAR(sum, area(poly), 1e-6 * area(poly));
  // Every sampled point of the polygon is in exactly one piece; no piece has points outside.
  for (double x = -1.0; x <= 21.0; x += 0.13) {
    for (double y = -1.0; y <= 13.0; y += 0.13) {
      const Eigen::Vector2d q{x, y};
      bool near_edge = distance_to_boundary(poly, q) < 1e-6;
      for (const auto& p : pieces) near_edge = near_edge || distance_to_boundary(p, q) < 1e-6;
      if (near_edge) continue;
      int in = 0;
      for (const auto& p : pieces) in += contains(p, q) ? 1 : 0;
      EXPECT_EQ(in, contains(poly, q) ? 1 : 0) << x << "," << y;
    }
  }
}

TEST(DivideVertical, RectangleIntoThreeEqualStrips) {
  expect_equal_tiling(rectangle(), 3);
  const auto pieces = divide_vertical(rectangle(), 4);
  EXPECT_NEAR(centroid(pieces[0]).x(), 2.5, 1e-9);
  EXPECT_NEAR(centroid(pieces[3]).x(), 17.5, 1e-9);
}
TEST(DivideVertical, TriangleIntoFiveEqualAreas) { expect_equal_tiling(triangle(), 5); }
TEST(DivideVertical, ConcaveLShapeIntoFour) { expect_equal_tiling(l_shape(), 4); }
TEST(DivideVertical, OnePieceIsTheWholeArea) {
  const auto pieces = divide_vertical(hexagon(), 1);
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_NEAR(area(pieces[0]), area(hexagon()), 1e-12);
}

TEST(Geometry, SimplePolygonChecks) {
  EXPECT_TRUE(is_simple(rectangle()));
  EXPECT_TRUE(is_simple(u_shape()));
  EXPECT_FALSE(is_simple(Polygon{{0, 0}, {2, 2}, {2, 0}, {0, 2}}));  // bow tie
  EXPECT_FALSE(is_simple(Polygon{{0, 0}, {1, 0}}));
}

TEST(Geometry, WrapAngleIntoMinusPiPi) {
  EXPECT_NEAR(wrap_angle(3.0 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.5), -0.5, 1e-12);
  EXPECT_NEAR(wrap_angle(2.0 * std::numbers::pi + 0.25), 0.25, 1e-12);
}

// A unicycle integrated with simulated time.
void drive(Eigen::Vector3d& pose, const VelocityCommand& c, double dt) {
  pose.x() += c.v * std::cos(pose.z()) * dt;
  pose.y() += c.v * std::sin(pose.z()) * dt;
  pose.z() = wrap_angle(pose.z() + c.w * dt);
}

TEST(PathFollower, FollowsTheCoveragePathToItsEndStayingClose) {
  const Polygon area{{0, 0}, {10, 0}, {10, 6}, {0, 6}};
  PathFollower f{coverage_path(area, 2.0), FollowerParams{}};
  Eigen::Vector3d pose{0.0, 0.0, 0.0};
  double worst = 0.0;
  int steps = 0;
  for (; steps < 20000 && !f.done(); ++steps) {
    drive(pose, f.step(pose), 0.05);
    worst = std::max(worst, distance_to_path(f.path(), pose.head<2>()));
  }
  EXPECT_TRUE(f.done());
  EXPECT_LT(worst, 0.5);
  EXPECT_NEAR(f.progress(), f.length(), 0.3);
}

TEST(PathFollower, StandoffPointStopsShortOfTheTarget) {
  const auto p = standoff_point({0, 0}, {10, 0}, 0.6);
  EXPECT_NEAR(p.x(), 9.4, 1e-12);
  EXPECT_NEAR(p.y(), 0.0, 1e-12);
  EXPECT_EQ(standoff_point({0, 0}, {0.2, 0}, 0.6), Eigen::Vector2d(0, 0));
}

}  // namespace
}  // namespace cadre::bridge
