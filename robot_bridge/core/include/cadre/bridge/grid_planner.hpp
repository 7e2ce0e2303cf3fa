// GridPlanner: the global planner on the robot's known map. An occupancy grid over the area's
// bounding box with the robot's footprint inflated into the obstacles, A* on it, and the coverage
// path of a patrol made to skip what lies inside obstacles.
//
//   GridPlanner planner{map, nav};                       // map: NavMap; nav: NavigationParams
//   Result<Path> p = planner.plan(from, to);             // kInfeasible: no path (the message says why)
//   Path c = planner.coverage(coverage_path(area, 2.0), from);   // obstacle parts skipped, detours planned
//   planner.plan(from, to, sensed);                      // sensed: sonar points, inflated like obstacles
//
// Grid: cells of `resolution` m; a cell is blocked when its centre is outside the area, or inside
// an obstacle, or closer than inflation() (robot_radius + margin) to one. The area boundary is not
// inflated (a coverage path walks along it; the robot's centre only has to stay inside).
// plan(): a straight segment when it is clear (checked every resolution / 2), else 8-connected
// A* (octile costs and heuristic, no corner cutting, ties broken by cell index: deterministic),
// then shortened by line of sight (each vertex joined to the farthest later one it sees). A start
// in a blocked cell (pushed into the inflation band) leaves by the nearest free cell within
// `escape_m`; a goal in a blocked cell is replaced by the nearest free cell within `goal_slack_m`
// (else kInfeasible "inside an obstacle"). No map: plan() is the straight segment, or, when sensed
// points block it, A* on a grid over the segment's box grown by 3 m.
// coverage(): the polyline sampled every resolution; runs of free samples are kept, each gap
// (samples in blocked cells) is replaced by a planned detour from the last free sample to the
// first free one after it; a run that cannot be reached is dropped. The result's every vertex is
// in a free cell. Complexity: build O(cells * obstacle edges); plan O(cells log cells).
// Thread-safety: const methods may be called from several threads; no mutation after build.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/common/error.hpp"

namespace cadre::bridge {

class GridPlanner {
 public:
  GridPlanner() = default;   // no map: straight lines, around sensed points on a local grid
  explicit GridPlanner(const NavigationParams& params);   // no map, with the params' inflation
  GridPlanner(const NavMap& map, const NavigationParams& params);

  [[nodiscard]] bool has_map() const { return !blocked_.empty(); }
  // From `from` to `to` avoiding the map's inflated obstacles and the inflated `sensed` points.
  [[nodiscard]] Result<Path> plan(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                  std::span<const Eigen::Vector2d> sensed = {}) const;
  // A coverage path (geometry.hpp) with the parts inside inflated obstacles skipped; `from` is
  // where the robot is (the path starts with a planned leg to the first free point when needed).
  [[nodiscard]] Path coverage(const Path& path, const Eigen::Vector2d& from) const;
  // Whether the robot's centre may be at `p` (inside the area, clear of inflated obstacles and,
  // when given, of the inflated sensed points).
  [[nodiscard]] bool free(const Eigen::Vector2d& p, std::span<const Eigen::Vector2d> sensed = {}) const;
  // Whether the segment a-b is free everywhere (sampled every resolution / 2).
  [[nodiscard]] bool segment_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                  std::span<const Eigen::Vector2d> sensed = {}) const;

  [[nodiscard]] std::size_t width() const { return nx_; }
  [[nodiscard]] std::size_t height() const { return ny_; }
  [[nodiscard]] std::size_t blocked_cells() const;
  [[nodiscard]] double escape_m() const { return escape_m_; }
  [[nodiscard]] double goal_slack_m() const { return goal_slack_m_; }
  void set_escape_m(double m) { escape_m_ = m; }
  void set_goal_slack_m(double m) { goal_slack_m_ = m; }

 private:
  using Cells = std::vector<std::uint8_t>;
  [[nodiscard]] bool in_grid(long i, long j) const;
  [[nodiscard]] std::size_t index(long i, long j) const;
  [[nodiscard]] std::pair<long, long> cell_of(const Eigen::Vector2d& p) const;
  [[nodiscard]] Eigen::Vector2d centre(std::size_t index) const;
  [[nodiscard]] Cells with_sensed(std::span<const Eigen::Vector2d> sensed) const;
  [[nodiscard]] bool free_in(const Cells& cells, const Eigen::Vector2d& p) const;
  [[nodiscard]] bool segment_free_in(const Cells& cells, const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
  [[nodiscard]] std::optional<std::size_t> nearest_free(const Cells& cells, const Eigen::Vector2d& p,
                                                        double within) const;

  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double res_ = 0.1;
  double inflation_ = 0.45;
  double escape_m_ = 1.0;
  double goal_slack_m_ = 1.0;
  std::size_t nx_ = 0, ny_ = 0;
  Cells blocked_;
};

}  // namespace cadre::bridge
