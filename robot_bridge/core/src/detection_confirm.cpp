#include "cadre/bridge/detection_confirm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace cadre::bridge {

DetectionConfirmer::DetectionConfirmer(ConfirmParams params) : params_(params) {
  params_.window = std::max(1, params_.window);
  params_.min_hits = std::clamp(params_.min_hits, 1, params_.window);
  params_.gate_m = std::max(0.0, params_.gate_m);
}

Eigen::Vector2d DetectionConfirmer::Track::mean() const {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& s : seen) sum += s.at;
  return seen.empty() ? sum : Eigen::Vector2d{sum / static_cast<double>(seen.size())};
}

void DetectionConfirmer::clear() {
  tracks_.clear();
  frames_ = 0;
}

std::vector<ConfirmedDetection> DetectionConfirmer::frame(const std::vector<Eigen::Vector2d>& positions) {
  const std::uint64_t now = ++frames_;
  const auto window = static_cast<std::uint64_t>(params_.window);
  // Nearest pairs first: each track takes at most one position of this frame.
  std::vector<Eigen::Vector2d> means;
  means.reserve(tracks_.size());
  for (const auto& t : tracks_) means.push_back(t.mean());
  struct Pair {
    double d;
    std::size_t track, pos;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    for (std::size_t p = 0; p < positions.size(); ++p) {
      const double d = (positions[p] - means[t]).norm();
      if (d <= params_.gate_m) pairs.push_back({d, t, p});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.d != b.d ? a.d < b.d : (a.track != b.track ? a.track < b.track : a.pos < b.pos);
  });
  std::vector<bool> track_used(tracks_.size(), false), pos_used(positions.size(), false);
  for (const auto& pr : pairs) {
    if (track_used[pr.track] || pos_used[pr.pos]) continue;
    track_used[pr.track] = pos_used[pr.pos] = true;
    tracks_[pr.track].seen.push_back({now, positions[pr.pos]});
  }
  for (std::size_t p = 0; p < positions.size(); ++p) {
    if (!pos_used[p]) tracks_.push_back(Track{{Seen{now, positions[p]}}, false});
  }
  // The window: the last `window` frames, this one included.
  for (auto& t : tracks_) {
    while (!t.seen.empty() && t.seen.front().frame + window <= now) t.seen.pop_front();
  }
  std::erase_if(tracks_, [](const Track& t) { return t.seen.empty(); });

  std::vector<ConfirmedDetection> out;
  for (auto& t : tracks_) {
    if (t.confirmed || t.seen.size() < static_cast<std::size_t>(params_.min_hits)) continue;
    t.confirmed = true;
    ConfirmedDetection c;
    c.mean = t.mean();
    double sq = 0.0;
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (const auto& s : t.seen) {
      const Eigen::Vector2d e = s.at - c.mean;
      const double d = e.norm();
      sq += d * d;
      scatter += e * e.transpose();
      c.max_dev_m = std::max(c.max_dev_m, d);
    }
    const double n = static_cast<double>(t.seen.size());
    c.spread_m = std::sqrt(sq / n);
    if (t.seen.size() > 1) c.covariance = scatter / (n - 1.0);
    // The larger eigenvalue of a symmetric 2x2 matrix, in closed form.
    const double half_trace = 0.5 * (c.covariance(0, 0) + c.covariance(1, 1));
    const double half_diff = 0.5 * (c.covariance(0, 0) - c.covariance(1, 1));
    const double major = half_trace + std::hypot(half_diff, c.covariance(0, 1));
    c.sigma_m = std::sqrt(std::max(0.0, major));
    c.hits = static_cast<int>(t.seen.size());
    c.window = static_cast<int>(std::min(now, window));
    out.push_back(c);
  }
  return out;
}

ObjectIds::ObjectIds(std::string prefix) : prefix_(std::move(prefix)), next_(std::make_shared<std::uint64_t>(1)) {}

std::string ObjectIds::run_prefix(std::string_view agent_id, std::int64_t start_utc_ms) {
  return fmt::format("{}.{}", agent_id, start_utc_ms);
}

std::string ObjectIds::next() { return fmt::format("{}-{}", prefix_, (*next_)++); }

}  // namespace cadre::bridge
