#include "cadre/bridge/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "cadre/common/error.hpp"

namespace cadre::bridge {

namespace {

constexpr double kEps = 1e-12;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

int orientation(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const double v = cross(b - a, c - a);
  if (v > kEps) return 1;
  if (v < -kEps) return -1;
  return 0;
}

bool on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& q) {
  return q.x() <= std::max(a.x(), b.x()) + kEps && q.x() >= std::min(a.x(), b.x()) - kEps &&
         q.y() <= std::max(a.y(), b.y()) + kEps && q.y() >= std::min(a.y(), b.y()) - kEps;
}

bool segments_intersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                        const Eigen::Vector2d& d) {
  const int o1 = orientation(a, b, c);
  const int o2 = orientation(a, b, d);
  const int o3 = orientation(c, d, a);
  const int o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && on_segment(a, b, c)) return true;
  if (o2 == 0 && on_segment(a, b, d)) return true;
  if (o3 == 0 && on_segment(c, d, a)) return true;
  if (o4 == 0 && on_segment(c, d, b)) return true;
  return false;
}

// A place on the boundary: edge i (from vertex i to i+1) at fraction t.
struct BoundaryPoint {
  std::size_t edge = 0;
  double t = 0.0;
  Eigen::Vector2d at;
};

class Boundary {
 public:
  explicit Boundary(const Polygon& p) : p_(p), start_(p.size() + 1, 0.0) {
    for (std::size_t i = 0; i < p_.size(); ++i) start_[i + 1] = start_[i] + edge_length(i);
  }
  [[nodiscard]] double perimeter() const { return start_.back(); }
  [[nodiscard]] double arc(const BoundaryPoint& b) const { return start_[b.edge] + b.t * edge_length(b.edge); }

  // Appends the boundary from `a` to `b` the shorter way round (b included, a not).
  void walk(const BoundaryPoint& a, const BoundaryPoint& b, Path& out) const {
    const std::size_t n = p_.size();
    const double fwd = std::fmod(arc(b) - arc(a) + perimeter(), perimeter());
    const bool forward = fwd <= perimeter() - fwd;
    if (forward) {
      const bool same_edge = a.edge == b.edge && b.t >= a.t;
      if (!same_edge) {
        std::size_t v = (a.edge + 1) % n;
        for (std::size_t k = 0; k < n; ++k) {
          out.push_back(p_[v]);
          if (v == b.edge) break;
          v = (v + 1) % n;
        }
      }
    } else {
      const bool same_edge = a.edge == b.edge && b.t <= a.t;
      if (!same_edge) {
        std::size_t v = a.edge;  // the start vertex of a's edge
        for (std::size_t k = 0; k < n; ++k) {
          out.push_back(p_[v]);
          if (v == (b.edge + 1) % n) break;
          v = (v + n - 1) % n;
        }
      }
    }
    out.push_back(b.at);
  }

 private:
  [[nodiscard]] double edge_length(std::size_t i) const { return (p_[(i + 1) % p_.size()] - p_[i]).norm(); }
  const Polygon& p_;
  std::vector<double> start_;
};

void push_distinct(Path& path, const Eigen::Vector2d& q) {
  if (path.empty() || (path.back() - q).norm() > 1e-12) path.push_back(q);
}

}  // namespace

Polygon from_model(const reorg::Polygon& p) {
  Polygon out;
  out.reserve(p.size());
  for (const auto& q : p) out.emplace_back(q.x, q.y);
  return out;
}

reorg::Polygon to_model(const Polygon& p) {
  reorg::Polygon out;
  out.reserve(p.size());
  for (const auto& q : p) out.push_back({q.x(), q.y()});
  return out;
}

double signed_area(const Polygon& p) {
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) s += cross(p[i], p[(i + 1) % p.size()]);
  return s / 2.0;
}

double area(const Polygon& p) { return std::abs(signed_area(p)); }

Eigen::Vector2d centroid(const Polygon& p) {
  const double a = signed_area(p);
  if (std::abs(a) < kEps) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (const auto& q : p) m += q;
    return p.empty() ? m : Eigen::Vector2d(m / static_cast<double>(p.size()));
  }
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& a0 = p[i];
    const auto& a1 = p[(i + 1) % p.size()];
    c += (a0 + a1) * cross(a0, a1);
  }
  return c / (6.0 * a);
}

bool contains(const Polygon& p, const Eigen::Vector2d& q) {
  bool in = false;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    const auto& a = p[i];
    const auto& b = p[j];
    if ((a.y() > q.y()) != (b.y() > q.y())) {
      const double x = a.x() + (q.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (q.x() < x) in = !in;
    }
  }
  return in;
}

double distance_to_segment(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 < kEps) return (q - a).norm();
  const double t = std::clamp((q - a).dot(ab) / len2, 0.0, 1.0);
  return (q - (a + t * ab)).norm();
}

double distance_to_boundary(const Polygon& p, const Eigen::Vector2d& q) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) d = std::min(d, distance_to_segment(q, p[i], p[(i + 1) % p.size()]));
  return d;
}

double distance_to_path(const Path& path, const Eigen::Vector2d& q) {
  if (path.empty()) return std::numeric_limits<double>::infinity();
  if (path.size() == 1) return (q - path.front()).norm();
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) d = std::min(d, distance_to_segment(q, path[i], path[i + 1]));
  return d;
}

double path_length(const Path& path) {
  double s = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) s += (path[i + 1] - path[i]).norm();
  return s;
}

bool is_simple(const Polygon& p) {
  const std::size_t n = p.size();
  if (n < 3) return false;
  for (const auto& q : p) {
    if (!std::isfinite(q.x()) || !std::isfinite(q.y())) return false;
  }
  if (area(p) < kEps) return false;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) continue;
      if (segments_intersect(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])) return false;
    }
  }
  return true;
}

Polygon clip_half_plane(const Polygon& p, const Eigen::Vector2d& n, double c) {
  Polygon out;
  if (p.empty()) return out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& cur = p[i];
    const auto& next = p[(i + 1) % p.size()];
    const double dc = n.dot(cur) - c;
    const double dn = n.dot(next) - c;
    const bool in_cur = dc <= 0.0;
    const bool in_next = dn <= 0.0;
    if (in_cur) out.push_back(cur);
    if (in_cur != in_next) {
      const double t = dc / (dc - dn);
      out.push_back(cur + t * (next - cur));
    }
  }
  return out;
}

Polygon clip_x_band(const Polygon& p, double lo, double hi) {
  return clip_half_plane(clip_half_plane(p, Eigen::Vector2d{1.0, 0.0}, hi), Eigen::Vector2d{-1.0, 0.0}, -lo);
}

namespace {

// Sweep lines parallel to x: `lines` of them, evenly spaced over the y extent; the path walks the
// whole boundary first when `boundary_first`, else starts at the first segment. `flip`: the first
// line is swept towards -x (then every other line towards +x).
Path sweep_path(const Polygon& p, std::size_t lines, bool boundary_first, bool flip) {
  Path path;
  const std::size_t n = p.size();
  double ymin = p.front().y();
  double ymax = ymin;
  for (const auto& q : p) {
    ymin = std::min(ymin, q.y());
    ymax = std::max(ymax, q.y());
  }
  const double spacing = (ymax - ymin) / static_cast<double>(lines);

  // Sweep segments in boustrophedon order, as (start, end) boundary points.
  std::vector<std::pair<BoundaryPoint, BoundaryPoint>> segments;
  for (std::size_t k = 0; k < lines; ++k) {
    const double y = ymin + spacing * (static_cast<double>(k) + 0.5);
    std::vector<BoundaryPoint> hits;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& a = p[i];
      const auto& b = p[(i + 1) % n];
      const bool crosses = (a.y() <= y && y < b.y()) || (b.y() <= y && y < a.y());
      if (!crosses) continue;
      const double t = (y - a.y()) / (b.y() - a.y());
      hits.push_back({i, t, Eigen::Vector2d{a.x() + t * (b.x() - a.x()), y}});
    }
    std::sort(hits.begin(), hits.end(), [](const BoundaryPoint& l, const BoundaryPoint& r) {
      return l.at.x() < r.at.x() || (l.at.x() == r.at.x() && l.edge < r.edge);
    });
    std::vector<std::pair<BoundaryPoint, BoundaryPoint>> line;
    for (std::size_t h = 0; h + 1 < hits.size(); h += 2) line.emplace_back(hits[h], hits[h + 1]);
    if ((k % 2 == 1) != flip) {
      std::reverse(line.begin(), line.end());
      for (auto& seg : line) std::swap(seg.first, seg.second);
    }
    segments.insert(segments.end(), line.begin(), line.end());
  }

  const Boundary boundary{p};
  BoundaryPoint here{0, 0.0, p.front()};
  if (boundary_first || segments.empty()) {
    for (const auto& q : p) push_distinct(path, q);
    push_distinct(path, p.front());
  } else {
    here = segments.front().first;
    push_distinct(path, here.at);
  }
  for (const auto& [start, end] : segments) {
    Path walk;
    boundary.walk(here, start, walk);
    for (const auto& q : walk) push_distinct(path, q);
    push_distinct(path, end.at);
    here = end;
  }
  return path;
}

// The polygon's bounding box (p not empty).
Eigen::AlignedBox2d bounds(const Polygon& p) {
  Eigen::AlignedBox2d box{p.front()};
  for (const auto& q : p) box.extend(q);
  return box;
}

// Every point of the polygon within `reach` of the path, checked on samples: the grid's nodes
// inside the polygon and the boundary, both every `step`, each within reach - step * (sqrt 2 + 1/2)
// (so that every point between the samples is within reach too; see the header).
bool covers(const Polygon& p, const Path& path, double reach, double step) {
  const double need = reach - step * (std::numbers::sqrt2 + 0.5);
  if (need <= 0.0) return false;
  const Eigen::AlignedBox2d box = bounds(p);
  const double xmin = box.min().x(), xmax = box.max().x(), ymin = box.min().y(), ymax = box.max().y();
  for (double x = xmin; x <= xmax + step; x += step) {
    for (double y = ymin; y <= ymax + step; y += step) {
      const Eigen::Vector2d q{x, y};
      if (contains(p, q) && distance_to_path(path, q) > need) return false;
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d a = p[i];
    const Eigen::Vector2d b = p[(i + 1) % p.size()];
    const double len = (b - a).norm();
    const int k = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int j = 0; j <= k; ++j) {
      if (distance_to_path(path, a + (static_cast<double>(j) / k) * (b - a)) > need) return false;
    }
  }
  return true;
}

Eigen::Vector2d quarter_turn(const Eigen::Vector2d& q) { return {-q.y(), q.x()}; }     // +90 degrees
Eigen::Vector2d quarter_back(const Eigen::Vector2d& q) { return {q.y(), -q.x()}; }     // -90 degrees

}  // namespace

Path coverage_path(const Polygon& p, double sweep_width) { return coverage_path(p, sweep_width, CoverageOptions{}); }

Path coverage_path(const Polygon& p, double sweep_width, const CoverageOptions& options) {
  CADRE_EXPECTS(sweep_width > 0.0);
  if (p.size() < 3 || area(p) < kEps) return {};
  const Eigen::AlignedBox2d box = bounds(p);
  const double xmin = box.min().x(), xmax = box.max().x(), ymin = box.min().y(), ymax = box.max().y();
  // Lines along y (the polygon turned by -90 degrees, swept along x, turned back) when it is taller
  // than wide: fewer, longer lines, fewer turns.
  const bool turn = options.along_longer_side && (ymax - ymin) > (xmax - xmin);
  Polygon q = p;
  if (turn) {
    for (auto& v : q) v = quarter_back(v);
  }
  const double height = turn ? xmax - xmin : ymax - ymin;
  const auto lines = static_cast<std::size_t>(std::max(1.0, std::ceil(height / sweep_width - 1e-9)));
  Path path;
  bool done = false;
  if (!options.boundary_first) {
    // Without the boundary walk, when the lines alone (or with one more) cover it.
    for (std::size_t l = lines; l <= lines + 1 && !done; ++l) {
      path = sweep_path(q, l, false, options.first_line_reversed);
      done = covers(q, path, sweep_width / 2.0, sweep_width / 40.0);
    }
  }
  if (!done) path = sweep_path(q, lines, true, options.first_line_reversed);
  if (turn) {
    for (auto& v : path) v = quarter_turn(v);
  }
  return path;
}

std::vector<Polygon> divide_vertical(const Polygon& p, std::size_t count) {
  CADRE_EXPECTS(count >= 1);
  if (count == 1 || p.size() < 3) return std::vector<Polygon>(count == 1 ? 1 : count, p);
  double xmin = p.front().x();
  double xmax = xmin;
  for (const auto& q : p) {
    xmin = std::min(xmin, q.x());
    xmax = std::max(xmax, q.x());
  }
  const double total = area(p);
  auto left_of = [&](double c) { return area(clip_half_plane(p, Eigen::Vector2d{1.0, 0.0}, c)); };
  std::vector<double> cuts{xmin - 1.0};
  for (std::size_t k = 1; k < count; ++k) {
    const double target = total * static_cast<double>(k) / static_cast<double>(count);
    double lo = cuts.size() > 1 ? cuts.back() : xmin;
    double hi = xmax;
    for (int it = 0; it < 60; ++it) {
      const double mid = (lo + hi) / 2.0;
      (left_of(mid) < target ? lo : hi) = mid;
    }
    cuts.push_back((lo + hi) / 2.0);
  }
  cuts.push_back(xmax + 1.0);
  std::vector<Polygon> out;
  out.reserve(count);
  for (std::size_t k = 0; k < count; ++k) out.push_back(clip_x_band(p, cuts[k], cuts[k + 1]));
  return out;
}

double wrap_angle(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a <= 0.0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

}  // namespace cadre::bridge
