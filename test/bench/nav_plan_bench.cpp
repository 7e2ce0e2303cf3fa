// nav_plan_bench: the bridge's global planner (robot_bridge/core GridPlanner) timed on the lab and
// sim11 worlds: building the inflated grid, A* between seeded random free points (only pairs whose
// straight segment is blocked, so every sample runs A*), with sensed points added, and the coverage
// path of the whole area with its obstacle parts skipped. Prints percentiles (a tool, not a test;
// robot_bridge/core/README.md has the numbers).
//
//   nav_plan_bench [--samples N] [--seed S] WORLD.yaml...    (default: config/worlds ied-lab, sim11)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/grid_planner.hpp"
#include "cadre/bridge/nav_map.hpp"

namespace {

using cadre::bridge::GridPlanner;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string percentiles(std::vector<double> v) {
  if (v.empty()) return "no samples";
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))]; };
  return fmt::format("n={} p50={:.3f} p90={:.3f} p99={:.3f} max={:.3f} ms", v.size(), at(0.50), at(0.90), at(0.99),
                     v.back());
}

}  // namespace

int main(int argc, char** argv) {
  int samples = 500;
  unsigned seed = 1;
  std::vector<std::string> worlds;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) samples = std::stoi(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = static_cast<unsigned>(std::stoul(argv[++i]));
    else worlds.push_back(a);
  }
  if (worlds.empty()) {
    worlds = {std::string{CADRE_SOURCE_DIR} + "/config/worlds/ied-lab.yaml",
              std::string{CADRE_SOURCE_DIR} + "/config/worlds/sim11.yaml"};
  }
  for (const auto& w : worlds) {
    auto map = cadre::bridge::load_nav_map(w);
    if (!map) {
      std::fprintf(stderr, "%s\n", map.error().message.c_str());
      return 2;
    }
    const cadre::bridge::NavigationParams nav;   // the defaults: 0.1 m cells, 0.45 m inflation
    std::vector<double> build;
    GridPlanner planner;
    for (int k = 0; k < 20; ++k) {
      const auto t0 = Clock::now();
      planner = GridPlanner{*map, nav};
      build.push_back(ms_since(t0));
    }
    std::mt19937 rng{seed};
    double lo_x = map->area.front().x(), hi_x = lo_x, lo_y = map->area.front().y(), hi_y = lo_y;
    for (const auto& p : map->area) {
      lo_x = std::min(lo_x, p.x()), hi_x = std::max(hi_x, p.x()), lo_y = std::min(lo_y, p.y()), hi_y = std::max(hi_y, p.y());
    }
    std::uniform_real_distribution<double> ux{lo_x, hi_x}, uy{lo_y, hi_y};
    auto free_point = [&] {
      for (;;) {
        const Eigen::Vector2d p{ux(rng), uy(rng)};
        if (planner.free(p)) return p;
      }
    };
    std::vector<double> plain, sensed_ms, lengths;
    int failures = 0;
    while (static_cast<int>(plain.size()) < samples) {
      const Eigen::Vector2d a = free_point(), b = free_point();
      if (planner.segment_free(a, b)) continue;   // a straight line: no A*
      const auto t0 = Clock::now();
      auto p = planner.plan(a, b);
      plain.push_back(ms_since(t0));
      if (!p) ++failures;
      else lengths.push_back(cadre::bridge::path_length(*p) / (b - a).norm());
      // The same with 100 sensed points (a sonar's worth) around the middle.
      std::vector<Eigen::Vector2d> sensed;
      const Eigen::Vector2d mid = 0.5 * (a + b);
      std::uniform_real_distribution<double> off{-1.5, 1.5};
      for (int k = 0; k < 100; ++k) sensed.emplace_back(mid.x() + off(rng), mid.y() + off(rng));
      const auto t1 = Clock::now();
      (void)planner.plan(a, b, sensed);
      sensed_ms.push_back(ms_since(t1));
    }
    std::vector<double> coverage;
    std::size_t coverage_points = 0;
    for (int k = 0; k < 10; ++k) {
      const cadre::bridge::Path raw = cadre::bridge::coverage_path(map->area, 2.0);
      const auto t0 = Clock::now();
      const auto c = planner.coverage(raw, map->area.front());
      coverage.push_back(ms_since(t0));
      coverage_points = c.size();
    }
    std::sort(lengths.begin(), lengths.end());
    fmt::print("{} ({}): grid {} x {} cells, {} blocked; {} obstacles on the map\n", map->name, w, planner.width(),
               planner.height(), planner.blocked_cells(), map->obstacles.size());
    fmt::print("  build grid:            {}\n", percentiles(build));
    fmt::print("  plan (A*):             {}; {} without a path; length / straight p50 {:.2f}\n", percentiles(plain),
               failures, lengths.empty() ? 0.0 : lengths[lengths.size() / 2]);
    fmt::print("  plan + 100 sensed pts: {}\n", percentiles(sensed_ms));
    fmt::print("  coverage (area, 2 m):  {} ({} waypoints)\n", percentiles(coverage), coverage_points);
  }
  return 0;
}
