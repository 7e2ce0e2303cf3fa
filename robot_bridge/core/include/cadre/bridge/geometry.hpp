// Planar geometry for the role behaviours: polygons, half-plane clipping, the boustrophedon
// (lawnmower) coverage path and the division of an area into strips of equal area.
//
//   Polygon area{{0, 0}, {20, 0}, {20, 10}, {0, 10}};
//   Path p = coverage_path(area, 2.0);              // every point of `area` within 1 m of p
//   std::vector<Polygon> strips = divide_vertical(area, 3);   // 3 strips, equal areas
//
// Polygons are simple (no self-intersection), given in either orientation, without repeating the
// first vertex. Functions are pure and deterministic (no randomness, no unordered containers).
//
// coverage_path guarantees, for any simple polygon:
//   coverage: every point of the polygon is within sweep_width / 2 of the path;
//   inside:   every point of the path is inside the polygon or on its boundary.
// How: sweep lines parallel to x, at most sweep_width apart and the first and last within
// sweep_width / 2 of the polygon's y extremes, are clipped to the polygon (even-odd); the path
// first walks the whole boundary, then visits the clipped segments boustrophedon-fashion
// (alternating direction per line), joining consecutive segment ends along the boundary (the
// shorter way round). A point whose vertical projection onto the nearest line falls inside the
// polygon is within half a spacing of that line's segment; one whose projection falls outside
// has the boundary between itself and that line, so within half a spacing of the boundary walk.
// Boundary connectors keep the path inside concave polygons too; for convex ones they are the
// short side-edge pieces a plain lawnmower would drive anyway.
// With CoverageOptions{.along_longer_side = true}, the polygon is turned a quarter when it is
// taller than wide, swept, and the path turned back: lines parallel to its longer side. With
// .boundary_first = false, the boundary walk is left out when the lines cover the polygon without
// it: checked with the grid's nodes inside the polygon and the boundary sampled, both every
// sweep_width / 40, each within sweep_width / 2 - step (sqrt 2 + 1/2) of the path; any point of
// the polygon is within step (sqrt 2 + 1/2) of such a sample, so the guarantees above still hold
// exactly (a rectangle swept along a side needs no walk; a triangle's corners do). The path then
// starts at the first line's start.
// Complexity: O(lines * vertices) for the path; the check O(area / step^2 * path vertices).
//
// divide_vertical cuts with vertical lines found by bisection on the clipped area (60
// iterations: cuts exact to ~1e-15 of the width). Pieces of a concave polygon may consist of
// several parts joined by zero-width bridges (Sutherland-Hodgman clipping); their area and
// even-odd interior are still exact.
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cadre/reorg/value.hpp"

namespace cadre::bridge {

using Polygon = std::vector<Eigen::Vector2d>;
using Path = std::vector<Eigen::Vector2d>;  // a polyline

[[nodiscard]] Polygon from_model(const reorg::Polygon& p);
[[nodiscard]] reorg::Polygon to_model(const Polygon& p);
[[nodiscard]] inline reorg::Point to_model(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }
[[nodiscard]] inline Eigen::Vector2d from_model(const reorg::Point& p) { return {p.x, p.y}; }

// Shoelace; positive for counter-clockwise.
[[nodiscard]] double signed_area(const Polygon& p);
[[nodiscard]] double area(const Polygon& p);
[[nodiscard]] Eigen::Vector2d centroid(const Polygon& p);
// Even-odd rule. Points on the boundary may go either way: use distance_to_boundary for those.
[[nodiscard]] bool contains(const Polygon& p, const Eigen::Vector2d& q);
[[nodiscard]] double distance_to_boundary(const Polygon& p, const Eigen::Vector2d& q);
[[nodiscard]] double distance_to_segment(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b);
[[nodiscard]] double distance_to_path(const Path& path, const Eigen::Vector2d& q);
[[nodiscard]] double path_length(const Path& path);
// At least 3 vertices, finite coordinates, non-zero area, no two non-adjacent edges crossing.
[[nodiscard]] bool is_simple(const Polygon& p);

// The part of `p` where n . x <= c (Sutherland-Hodgman against one half-plane).
[[nodiscard]] Polygon clip_half_plane(const Polygon& p, const Eigen::Vector2d& n, double c);
// The part of `p` with lo <= x <= hi.
[[nodiscard]] Polygon clip_x_band(const Polygon& p, double lo, double hi);

// Preconditions: `p` simple, sweep_width > 0. An empty path for a degenerate polygon.
[[nodiscard]] Path coverage_path(const Polygon& p, double sweep_width);
// The same guarantees with choices (coverage_path(p, w) is {true-boundary walk, lines along x}).
struct CoverageOptions {
  // Lines parallel to the longer side of the polygon's bounding box (a tall strip: along y), so
  // that a strip is covered with few long lines instead of many short ones and their turns.
  bool along_longer_side = false;
  // Walk the whole boundary first. When false, the walk is left out if the lines alone (or with one
  // more line) provably cover the polygon (checked on samples: see the header); else it is kept.
  bool boundary_first = true;
  // The first line swept the other way (its end is then the path's start): with the path reversed,
  // the four ways to start a boustrophedon (a start at either end of either outer line).
  bool first_line_reversed = false;
};
[[nodiscard]] Path coverage_path(const Polygon& p, double sweep_width, const CoverageOptions& options);

// `count` >= 1 pieces left to right, each of area(p) / count, that tile `p`.
[[nodiscard]] std::vector<Polygon> divide_vertical(const Polygon& p, std::size_t count);

// Angle wrapped into (-pi, pi].
[[nodiscard]] double wrap_angle(double a);

}  // namespace cadre::bridge
