#include "cadre/reorg/objects.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <limits>

#include <fmt/format.h>

namespace cadre::reorg {

namespace {

using json = nlohmann::json;

std::string object_id(std::uint64_t n) { return fmt::format("object-{}", n); }

}  // namespace

Result<ObjectTable::Association> ObjectTable::associate(const AppEvent& report, const std::string& reporter) {
  CADRE_EXPECTS(is_report(report));
  const ObjectPolicy& p = *policy_;
  auto pos = report.params.find(p.position_param);
  const Point* at = pos == report.params.end() ? nullptr : std::get_if<Point>(&pos->second);
  if (at == nullptr || !std::isfinite(at->x) || !std::isfinite(at->y)) {
    return fail(ErrorCode::kInvalidInput, "object report '{}': no point parameter '{}'", report.cls.value(),
                p.position_param);
  }
  // The reporter's uncertainty, if it sends one (0: not estimated).
  double sigma = 0.0;
  if (auto sp = report.params.find(p.sigma_param); !p.sigma_param.empty() && sp != report.params.end()) {
    const auto* d = std::get_if<double>(&sp->second);
    const auto* i = std::get_if<std::int64_t>(&sp->second);
    sigma = d != nullptr ? *d : i != nullptr ? static_cast<double>(*i) : -1.0;
    if (!std::isfinite(sigma) || sigma < 0.0 || sigma > 1e6) {
      return fail(ErrorCode::kInvalidInput, "object report '{}': parameter '{}' must be a number of metres >= 0",
                  report.cls.value(), p.sigma_param);
    }
  }
  std::string reported_as = "?";
  if (auto id = report.params.find(p.id_param); id != report.params.end()) {
    if (const auto* s = std::get_if<std::string>(&id->second)) reported_as = *s;
  }
  const auto merge_into = [&](std::uint64_t n, double d, bool named) {
    TrackedObject& o = objects_.at(n);
    if (named) {
      o.position = *at;  // it is where the report says now (e.g. carried there)
      o.sigma_m = sigma;
    } else if (o.sigma_m > 0.0 && sigma > 0.0) {
      const double vo = o.sigma_m * o.sigma_m;
      const double vr = sigma * sigma;
      const double w = std::min(vr / vo, static_cast<double>(kMaxWeight));
      o.position = Point{(o.position.x * w + at->x) / (w + 1.0), (o.position.y * w + at->y) / (w + 1.0)};
      o.sigma_m = std::max(kMinSigma, std::sqrt(vo * vr / (vo + vr)));
    } else {
      const double w = static_cast<double>(std::min(o.reports, kMaxWeight));
      o.position = Point{(o.position.x * w + at->x) / (w + 1.0), (o.position.y * w + at->y) / (w + 1.0)};
    }
    ++o.reports;
    o.last_reporter = reporter;
    ++merged_;
    Association out;
    out.merged = true;
    out.object = o.id;
    out.log = named ? fmt::format("object report '{}' of {} at ({:g}, {:g}) names {}: it is there now ({} reports): "
                                  "merged",
                                  reported_as, reporter, at->x, at->y, o.id, o.reports)
                    : fmt::format("object report '{}' of {} at ({:g}, {:g}) is {} ({:.2f} m from it; {} reports): "
                                  "merged",
                                  reported_as, reporter, at->x, at->y, o.id, d, o.reports);
    return out;
  };
  // A report naming a known object by the table's id is that object.
  if (const TrackedObject* named = find(reported_as)) {
    const std::uint64_t n = std::stoull(named->id.substr(7));
    return merge_into(n, std::hypot(named->position.x - at->x, named->position.y - at->y), true);
  }
  // The nearest known object within its gate (the lowest number on a tie).
  const TrackedObject* nearest = nullptr;
  std::uint64_t nearest_n = 0;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [n, o] : objects_) {
    const double d = std::hypot(o.position.x - at->x, o.position.y - at->y);
    const double gate = o.sigma_m > 0.0 && sigma > 0.0
                            ? std::max(p.gate_m, kGateSigmas * std::hypot(o.sigma_m, sigma))
                            : p.gate_m;
    if (d <= gate && d < best) {
      best = d;
      nearest = &o;
      nearest_n = n;
    }
  }
  if (nearest != nullptr) return merge_into(nearest_n, best, false);
  Association out;
  const std::uint64_t n = next_++;
  TrackedObject o{object_id(n), *at, sigma, 1, reporter, reporter};
  out.object = o.id;
  AppEvent event = report;
  event.params.insert_or_assign(p.id_param, Value{o.id});
  event.params.erase(p.sigma_param);  // the table's, not the goal model's
  out.event = std::move(event);
  out.log = sigma > 0.0 ? fmt::format("object report '{}' of {} at ({:g}, {:g}) sigma {:g} m: new object {}",
                                      reported_as, reporter, at->x, at->y, sigma, o.id)
                        : fmt::format("object report '{}' of {} at ({:g}, {:g}): new object {}", reported_as,
                                      reporter, at->x, at->y, o.id);
  objects_.emplace(n, std::move(o));
  while (objects_.size() > kMaxObjects) objects_.erase(objects_.begin());
  return out;
}

std::optional<AppEvent> ObjectTable::refined(const AppEvent& e) const {
  if (!policy_ || e.cls == policy_->report) return std::nullopt;
  auto id = e.params.find(policy_->id_param);
  auto pos = e.params.find(policy_->position_param);
  if (id == e.params.end() || pos == e.params.end() || !std::holds_alternative<Point>(pos->second)) return std::nullopt;
  const auto* name = std::get_if<std::string>(&id->second);
  const TrackedObject* o = name != nullptr ? find(*name) : nullptr;
  if (o == nullptr) return std::nullopt;
  AppEvent out = e;
  out.params.insert_or_assign(policy_->position_param, Value{o->position});
  return out;
}

// "object-N" -> the table's object N, if it holds it.
const TrackedObject* ObjectTable::find(std::string_view id) const {
  constexpr std::string_view kPrefix = "object-";
  if (!id.starts_with(kPrefix) || id.size() == kPrefix.size() || id.size() > kPrefix.size() + 20) return nullptr;
  std::uint64_t n = 0;
  for (const char c : id.substr(kPrefix.size())) {
    if (c < '0' || c > '9') return nullptr;
    const auto digit = static_cast<std::uint64_t>(c - '0');
    if (n > (std::numeric_limits<std::uint64_t>::max() - digit) / 10) return nullptr;
    n = n * 10 + digit;
  }
  auto it = objects_.find(n);
  return it != objects_.end() && it->second.id == id ? &it->second : nullptr;
}

json ObjectTable::encode() const {
  json list = json::array();
  for (const auto& [n, o] : objects_) {
    json e{{"n", n},
           {"x", o.position.x},
           {"y", o.position.y},
           {"reports", o.reports},
           {"first_reporter", o.first_reporter},
           {"last_reporter", o.last_reporter}};
    if (o.sigma_m > 0.0) e["sigma"] = o.sigma_m;  // absent: not known (and snapshots from before it)
    list.push_back(std::move(e));
  }
  return {{"next", next_}, {"merged", merged_}, {"objects", std::move(list)}};
}

Result<ObjectTable> ObjectTable::decode(std::optional<ObjectPolicy> policy, const json& j) {
  auto bad = [](std::string_view what) { return fail(ErrorCode::kInvalidInput, "objects: {}", what); };
  if (!j.is_object() || !j.contains("next") || !j.contains("merged") || !j.contains("objects")) {
    return bad("must be an object with next, merged and objects");
  }
  const json& next = j.at("next");
  const json& merged = j.at("merged");
  const json& list = j.at("objects");
  if (!next.is_number_unsigned() || !merged.is_number_unsigned() || !list.is_array()) {
    return bad("next and merged must be unsigned integers, objects a list");
  }
  if (list.size() > kMaxObjects) return bad(fmt::format("more than {} objects", kMaxObjects));
  ObjectTable t{std::move(policy)};
  t.next_ = next.get<std::uint64_t>();
  t.merged_ = merged.get<std::uint64_t>();
  if (t.next_ == 0) return bad("next must be at least 1");
  std::uint64_t last = 0;
  for (const json& e : list) {
    const auto field = [&](const char* k) -> const json* { return e.is_object() && e.contains(k) ? &e.at(k) : nullptr; };
    const json* n = field("n");
    const json* x = field("x");
    const json* y = field("y");
    const json* reports = field("reports");
    const json* first = field("first_reporter");
    const json* latest = field("last_reporter");
    if (n == nullptr || !n->is_number_unsigned() || x == nullptr || !x->is_number() || y == nullptr ||
        !y->is_number() || reports == nullptr || !reports->is_number_unsigned() || first == nullptr ||
        !first->is_string() || latest == nullptr || !latest->is_string()) {
      return bad("an object must have n, x, y, reports, first_reporter and last_reporter");
    }
    const auto num = n->get<std::uint64_t>();
    const Point at{x->get<double>(), y->get<double>()};
    if (num <= last || num >= t.next_) return bad(fmt::format("object number {} out of order or not below next", num));
    if (!std::isfinite(at.x) || !std::isfinite(at.y)) return bad(fmt::format("object {}: position not finite", num));
    if (reports->get<std::uint64_t>() == 0) return bad(fmt::format("object {}: no reports", num));
    double sigma = 0.0;
    if (const json* sg = field("sigma")) {
      if (!sg->is_number() || !std::isfinite(sg->get<double>()) || sg->get<double>() < 0.0) {
        return bad(fmt::format("object {}: sigma must be a finite number >= 0", num));
      }
      sigma = sg->get<double>();
    }
    last = num;
    t.objects_.emplace(num, TrackedObject{object_id(num), at, sigma, reports->get<std::uint64_t>(),
                                          first->get<std::string>(), latest->get<std::string>()});
  }
  return t;
}

std::string ObjectTable::digest_text() const { return encode().dump(); }

}  // namespace cadre::reorg
