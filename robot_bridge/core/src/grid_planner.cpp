#include "cadre/bridge/grid_planner.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <tuple>

#include <fmt/format.h>

namespace cadre::bridge {

namespace {

constexpr std::uint8_t kFree = 0;
constexpr std::uint8_t kBlocked = 1;

struct Box {
  Eigen::Vector2d lo, hi;
};

Box bounds(const Polygon& p, double grow) {
  Box b{p.front(), p.front()};
  for (const auto& q : p) {
    b.lo = b.lo.cwiseMin(q);
    b.hi = b.hi.cwiseMax(q);
  }
  b.lo -= Eigen::Vector2d::Constant(grow);
  b.hi += Eigen::Vector2d::Constant(grow);
  return b;
}

bool in_box(const Box& b, const Eigen::Vector2d& q) {
  return q.x() >= b.lo.x() && q.x() <= b.hi.x() && q.y() >= b.lo.y() && q.y() <= b.hi.y();
}

std::string show(const Eigen::Vector2d& p) { return fmt::format("({:.2f}, {:.2f})", p.x(), p.y()); }

}  // namespace

GridPlanner::GridPlanner(const NavigationParams& params)
    : res_(params.resolution), inflation_(params.inflation()) {
  escape_m_ = std::max(1.0, 2.0 * inflation_);
  goal_slack_m_ = std::max(1.0, 2.0 * inflation_);
}

GridPlanner::GridPlanner(const NavMap& map, const NavigationParams& params)
    : res_(params.resolution), inflation_(params.inflation()) {
  if (map.area.size() < 3 || !(res_ > 0.0)) return;
  escape_m_ = std::max(1.0, 2.0 * inflation_);
  goal_slack_m_ = std::max(1.0, 2.0 * inflation_);
  const Box area = bounds(map.area, 0.0);
  origin_ = area.lo;
  nx_ = static_cast<std::size_t>(std::ceil((area.hi.x() - area.lo.x()) / res_));
  ny_ = static_cast<std::size_t>(std::ceil((area.hi.y() - area.lo.y()) / res_));
  nx_ = std::max<std::size_t>(nx_, 1);
  ny_ = std::max<std::size_t>(ny_, 1);
  blocked_.assign(nx_ * ny_, kFree);
  std::vector<Box> boxes;
  for (const auto& o : map.obstacles) boxes.push_back(bounds(o.polygon, inflation_));
  for (std::size_t k = 0; k < blocked_.size(); ++k) {
    const Eigen::Vector2d c = centre(k);
    // Cells straddling the area boundary count as inside: a coverage path walks along it.
    bool blocked = !contains(map.area, c) && distance_to_boundary(map.area, c) > 0.75 * res_;
    for (std::size_t o = 0; !blocked && o < map.obstacles.size(); ++o) {
      if (!in_box(boxes[o], c)) continue;
      const Polygon& poly = map.obstacles[o].polygon;
      blocked = contains(poly, c) || distance_to_boundary(poly, c) < inflation_;
    }
    blocked_[k] = blocked ? kBlocked : kFree;
  }
}

std::size_t GridPlanner::blocked_cells() const {
  return static_cast<std::size_t>(std::count(blocked_.begin(), blocked_.end(), kBlocked));
}

bool GridPlanner::in_grid(long i, long j) const {
  return i >= 0 && j >= 0 && static_cast<std::size_t>(i) < nx_ && static_cast<std::size_t>(j) < ny_;
}

std::size_t GridPlanner::index(long i, long j) const {
  return static_cast<std::size_t>(j) * nx_ + static_cast<std::size_t>(i);
}

std::pair<long, long> GridPlanner::cell_of(const Eigen::Vector2d& p) const {
  return {static_cast<long>(std::floor((p.x() - origin_.x()) / res_)),
          static_cast<long>(std::floor((p.y() - origin_.y()) / res_))};
}

Eigen::Vector2d GridPlanner::centre(std::size_t k) const {
  const auto i = static_cast<double>(k % nx_);
  const auto j = static_cast<double>(k / nx_);
  return origin_ + Eigen::Vector2d{(i + 0.5) * res_, (j + 0.5) * res_};
}

GridPlanner::Cells GridPlanner::with_sensed(std::span<const Eigen::Vector2d> sensed) const {
  Cells cells = blocked_;
  const auto reach = static_cast<long>(std::ceil(inflation_ / res_)) + 1;
  for (const auto& s : sensed) {
    const auto [ci, cj] = cell_of(s);
    for (long j = cj - reach; j <= cj + reach; ++j) {
      for (long i = ci - reach; i <= ci + reach; ++i) {
        if (!in_grid(i, j)) continue;
        const std::size_t k = index(i, j);
        if ((centre(k) - s).norm() < inflation_) cells[k] = kBlocked;
      }
    }
  }
  return cells;
}

bool GridPlanner::free_in(const Cells& cells, const Eigen::Vector2d& p) const {
  const auto [i, j] = cell_of(p);
  return in_grid(i, j) && cells[index(i, j)] == kFree;
}

bool GridPlanner::segment_free_in(const Cells& cells, const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  const double len = (b - a).norm();
  const auto n = static_cast<int>(std::ceil(len / (0.5 * res_)));
  for (int s = 0; s <= n; ++s) {
    const double t = n == 0 ? 0.0 : static_cast<double>(s) / n;
    if (!free_in(cells, a + t * (b - a))) return false;
  }
  return true;
}

bool GridPlanner::free(const Eigen::Vector2d& p, std::span<const Eigen::Vector2d> sensed) const {
  if (!has_map()) {
    return std::none_of(sensed.begin(), sensed.end(), [&](const Eigen::Vector2d& s) {
      return (s - p).norm() < inflation_;
    });
  }
  if (sensed.empty()) return free_in(blocked_, p);
  return free_in(with_sensed(sensed), p);
}

bool GridPlanner::segment_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                               std::span<const Eigen::Vector2d> sensed) const {
  if (!has_map()) {
    return std::none_of(sensed.begin(), sensed.end(), [&](const Eigen::Vector2d& s) {
      return distance_to_segment(s, a, b) < inflation_;
    });
  }
  if (sensed.empty()) return segment_free_in(blocked_, a, b);
  return segment_free_in(with_sensed(sensed), a, b);
}

std::optional<std::size_t> GridPlanner::nearest_free(const Cells& cells, const Eigen::Vector2d& p,
                                                     double within) const {
  const auto [ci, cj] = cell_of(p);
  const auto reach = static_cast<long>(std::ceil(within / res_)) + 1;
  std::optional<std::size_t> best;
  double best_d = within;
  for (long j = cj - reach; j <= cj + reach; ++j) {
    for (long i = ci - reach; i <= ci + reach; ++i) {
      if (!in_grid(i, j)) continue;
      const std::size_t k = index(i, j);
      if (cells[k] != kFree) continue;
      const double d = (centre(k) - p).norm();
      if (d < best_d - 1e-12) {
        best_d = d;
        best = k;
      }
    }
  }
  return best;
}

Result<Path> GridPlanner::plan(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                               std::span<const Eigen::Vector2d> sensed) const {
  if (!has_map()) {
    if (sensed.empty() || segment_free(from, to, sensed)) return Path{from, to};
    // Around the sensed points on a local grid: the segment's box grown by 3 m, no obstacles.
    constexpr double kGrow = 3.0;
    const Eigen::Vector2d lo = from.cwiseMin(to) - Eigen::Vector2d::Constant(kGrow);
    const Eigen::Vector2d hi = from.cwiseMax(to) + Eigen::Vector2d::Constant(kGrow);
    NavMap local;
    local.area = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
    NavigationParams p;
    p.resolution = res_;
    p.robot_radius = inflation_;
    p.margin = 0.0;
    GridPlanner grid{local, p};
    grid.escape_m_ = escape_m_;
    grid.goal_slack_m_ = goal_slack_m_;
    return grid.plan(from, to, sensed);
  }
  const Cells cells = sensed.empty() ? blocked_ : with_sensed(sensed);
  if (segment_free_in(cells, from, to)) return Path{from, to};

  // Start: leave the inflation band (or the outside) by the nearest free cell.
  std::size_t start = 0;
  bool escaped = false;
  if (free_in(cells, from)) {
    const auto [i, j] = cell_of(from);
    start = index(i, j);
  } else {
    auto s = nearest_free(cells, from, escape_m_);
    if (!s) return fail(ErrorCode::kInfeasible, "no path from {}: the start is blocked (no free cell within {:.1f} m)",
                        show(from), escape_m_);
    start = *s;
    escaped = true;
  }
  std::size_t goal = 0;
  bool goal_moved = false;
  if (free_in(cells, to)) {
    const auto [i, j] = cell_of(to);
    goal = index(i, j);
  } else {
    auto g = nearest_free(cells, to, goal_slack_m_);
    if (!g) return fail(ErrorCode::kInfeasible, "no path to {}: it is inside an obstacle (no free cell within {:.1f} m)",
                        show(to), goal_slack_m_);
    goal = *g;
    goal_moved = true;
  }

  // A*, 8-connected, octile.
  // Scratch per thread, reused (a fresh 1 MB per query made page faults a third of the time).
  const std::size_t n = cells.size();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  thread_local std::vector<float> g;
  thread_local std::vector<std::uint32_t> parent;
  thread_local std::vector<std::uint8_t> closed;
  const auto none = static_cast<std::uint32_t>(n);
  g.assign(n, kInf);
  parent.assign(n, none);
  closed.assign(n, 0);
  const auto gi = static_cast<long>(goal % nx_), gj = static_cast<long>(goal / nx_);
  auto h = [&](long i, long j) {
    const double dx = static_cast<double>(std::abs(i - gi)), dy = static_cast<double>(std::abs(j - gj));
    return (std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy)) * res_;
  };
  // Equal f: the deeper node first (larger g), then the lower index. In open space most nodes tie
  // on f; preferring depth runs straight at the goal instead of widening the front.
  using Item = std::tuple<double, double, std::size_t>;   // f, -g, cell
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  g[start] = 0.0F;
  open.emplace(h(static_cast<long>(start % nx_), static_cast<long>(start / nx_)), 0.0, start);
  bool found = false;
  while (!open.empty()) {
    const std::size_t k = std::get<2>(open.top());
    open.pop();
    if (closed[k] != 0) continue;
    closed[k] = 1;
    if (k == goal) {
      found = true;
      break;
    }
    const auto i = static_cast<long>(k % nx_), j = static_cast<long>(k / nx_);
    for (long dj = -1; dj <= 1; ++dj) {
      for (long di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0) continue;
        const long ni = i + di, nj = j + dj;
        if (!in_grid(ni, nj)) continue;
        const std::size_t m = index(ni, nj);
        if (cells[m] != kFree || closed[m] != 0) continue;
        if (di != 0 && dj != 0 && (cells[index(i + di, j)] != kFree || cells[index(i, j + dj)] != kFree)) continue;
        const double cost = static_cast<double>(g[k]) + ((di != 0 && dj != 0) ? std::sqrt(2.0) : 1.0) * res_;
        if (cost < static_cast<double>(g[m]) - 1e-9) {
          g[m] = static_cast<float>(cost);
          parent[m] = static_cast<std::uint32_t>(k);
          open.emplace(cost + h(ni, nj), -cost, m);
        }
      }
    }
  }
  if (!found) {
    return fail(ErrorCode::kInfeasible, "no path from {} to {}: obstacles close every way ({} of {} cells blocked)",
                show(from), show(to), std::count(cells.begin(), cells.end(), kBlocked), n);
  }
  Path cellpath;
  for (std::size_t k = goal; k != n; k = parent[k]) cellpath.push_back(centre(k));   // parent[start] == n
  std::reverse(cellpath.begin(), cellpath.end());
  if (!escaped) cellpath.front() = from;
  if (!goal_moved) cellpath.back() = to;

  // Line of sight: join each kept vertex to the farthest later one it sees (forward scan).
  Path out;
  if (escaped) out.push_back(from);
  std::size_t i = 0;
  out.push_back(cellpath.front());
  while (i + 1 < cellpath.size()) {
    std::size_t j = i + 1;
    while (j + 1 < cellpath.size() && segment_free_in(cells, cellpath[i], cellpath[j + 1])) ++j;
    out.push_back(cellpath[j]);
    i = j;
  }
  return out;
}

Path GridPlanner::coverage(const Path& path, const Eigen::Vector2d& from) const {
  if (!has_map() || path.empty()) return path;
  // Samples every resolution along the path, with the original vertices kept.
  struct Sample {
    Eigen::Vector2d p;
    bool vertex;
  };
  std::vector<Sample> samples;
  samples.push_back({path.front(), true});
  for (std::size_t k = 1; k < path.size(); ++k) {
    const Eigen::Vector2d a = path[k - 1], b = path[k];
    const auto n = static_cast<int>(std::ceil((b - a).norm() / res_));
    for (int s = 1; s < n; ++s) samples.push_back({a + (static_cast<double>(s) / n) * (b - a), false});
    samples.push_back({b, true});
  }
  // Runs of free samples.
  std::vector<Path> runs;
  bool in_run = false;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const bool ok = free_in(blocked_, samples[k].p);
    if (!ok) {
      in_run = false;
      continue;
    }
    if (!in_run) runs.emplace_back();
    in_run = true;
    const bool last_of_run = k + 1 == samples.size() || !free_in(blocked_, samples[k + 1].p);
    if (samples[k].vertex || runs.back().empty() || last_of_run) runs.back().push_back(samples[k].p);
  }
  Path out;
  for (const auto& run : runs) {
    // The first run is joined to where the robot is (a detour when the straight way is blocked);
    // each later one to the end of the previous.
    const Eigen::Vector2d at = out.empty() ? from : out.back();
    auto leg = plan(at, run.front());
    if (!leg) continue;   // unreachable: skipped
    if (out.empty()) {
      // A detour from a free `from` is kept; from a blocked one the route starts at the run.
      if (leg->size() > 2 && free_in(blocked_, at)) out.insert(out.end(), leg->begin(), leg->end() - 1);
    } else {
      out.insert(out.end(), leg->begin() + 1, leg->end() - 1);
    }
    for (const auto& q : run) {
      if (out.empty() || (out.back() - q).norm() > 1e-9) out.push_back(q);
    }
  }
  return out;
}

}  // namespace cadre::bridge
