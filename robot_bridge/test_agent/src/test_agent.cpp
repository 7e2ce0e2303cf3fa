#include "cadre/test_agent/test_agent.hpp"

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>

#include "cadre/bridge/outbox.hpp"
#include "cadre/bridge_dds/agent_link.hpp"
#include "cadre/reorg/dds/mapping.hpp"

namespace cadre::test_agent {

namespace wire = ::cadre::reorg::wire;
using reorg::AgentId;
using reorg::GoalId;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in{s};
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

std::optional<double> to_double(const std::string& s) {
  if (s.empty()) return std::nullopt;
  double v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc{} || p != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<std::int64_t> to_int(const std::string& s) {
  if (s.empty()) return std::nullopt;
  std::int64_t v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc{} || p != end) return std::nullopt;
  return v;
}

std::optional<reorg::Point> to_point(const std::string& s) {
  auto xy = split(s, ',');
  if (xy.size() != 2) return std::nullopt;
  auto x = to_double(xy[0]);
  auto y = to_double(xy[1]);
  if (!x || !y) return std::nullopt;
  return reorg::Point{*x, *y};
}

reorg::Value to_value(const std::string& s) {
  if (s.rfind("s:", 0) == 0) return s.substr(2);
  if (s.find(';') != std::string::npos) {
    reorg::Polygon poly;
    for (const auto& part : split(s, ';')) {
      auto p = to_point(part);
      if (!p) return s;
      poly.push_back(*p);
    }
    return poly;
  }
  if (auto p = to_point(s)) return *p;
  if (s == "true") return true;
  if (s == "false") return false;
  if (auto i = to_int(s)) return *i;
  if (auto d = to_double(s)) return *d;
  return s;
}

Result<GoalId> to_goal(const std::string& s) {
  auto v = to_int(s);
  if (!v || *v < 1) return fail(ErrorCode::kInvalidInput, "goal id '{}': expected a number >= 1", s);
  return GoalId{static_cast<std::uint64_t>(*v)};
}

}  // namespace

Result<std::map<std::string, double>> parse_possesses(const std::string& text) {
  std::map<std::string, double> out;
  if (text.empty()) return out;
  for (const auto& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      return fail(ErrorCode::kInvalidInput, "possesses '{}': expected capability=value", item);
    }
    auto v = to_double(item.substr(eq + 1));
    if (!v || *v < 0.0 || *v > 1.0) {
      return fail(ErrorCode::kInvalidInput, "possesses '{}': the value must be a number in [0, 1]", item);
    }
    out[item.substr(0, eq)] = *v;
  }
  return out;
}

Result<std::array<double, 3>> parse_pose(const std::string& text) {
  std::array<double, 3> out{0.0, 0.0, 0.0};
  const auto parts = split(text, ',');
  if (parts.size() != 2 && parts.size() != 3) {
    return fail(ErrorCode::kInvalidInput, "pose '{}': expected X,Y or X,Y,THETA", text);
  }
  for (std::size_t i = 0; i < parts.size(); ++i) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(parts[i].c_str(), &end);
    if (parts[i].empty() || end != parts[i].c_str() + parts[i].size() || errno != 0 || !std::isfinite(v)) {
      return fail(ErrorCode::kInvalidInput, "pose '{}': '{}' is not a finite number", text, parts[i]);
    }
    out[i] = v;
  }
  return out;
}

struct TestAgent::Impl {
  Config config;
  Output out;
  std::unique_ptr<bridge::FileStateStore> store;
  std::optional<bridge::Outbox> outbox;
  std::unique_ptr<bridge_dds::AgentLink> link;
  std::map<std::uint64_t, bridge_dds::HeldGoal> held;  // goal id -> what this agent pursues
  std::uint64_t highest_epoch = 0;

  static bridge::TimePoint at(std::int64_t now_ms) {
    using std::chrono::duration_cast;
    return bridge::TimePoint{duration_cast<bridge::Clock::duration>(std::chrono::milliseconds{now_ms})};
  }

  // What the outbox says is due (new ones, and resends every resend_ms).
  Result<void> send_due(std::int64_t now_ms) {
    for (const bridge::Outgoing& o : outbox->due(at(now_ms))) {
      wire::EventBody body = std::visit([](const auto& b) -> wire::EventBody { return b; }, o.body);
      wire::EventMessage m{wire::SenderId{o.sender}, o.seq, std::move(body), o.incarnation};
      if (auto ok = link->send(m); !ok) return ok;
    }
    return {};
  }

  Result<void> send(bridge::OutboxBody body, std::int64_t now_ms) {
    auto seq = outbox->enqueue(std::move(body), at(now_ms));
    if (!seq) return std::unexpected(seq.error());
    return send_due(now_ms);
  }

  void take_acks(const bridge_dds::LinkUpdate& u) {
    if (u.acked) {
      auto ok = outbox->acknowledge({u.incarnation, *u.acked, 0});
      if (!ok) out("error outbox: " + ok.error().message);
      (void)link->forget_through(*u.acked);  // nobody needs them any more
    }
    if (u.renew_above) {
      auto r = outbox->acknowledge({outbox->incarnation(), 0, *u.renew_above});
      if (!r) {
        out("error outbox: " + r.error().message);
      } else if (r->renewal) {
        if (auto ok = link->set_incarnation(r->renewal->to); !ok) out("error " + ok.error().message);
        out(fmt::format("incarnation {} renumbered {}", r->renewal->to, r->renewal->renumbered));
      }
    }
  }

  // Prints what changed, never two epochs at once: `epoch N` first, then what the newer
  // primary did not keep (withdrawn), then what it assigns (goals kept across the change are
  // stated again with the new epoch). AgentLink applies the epoch rule itself.
  void report(const bridge_dds::LinkUpdate& u) {
    for (const auto& e : u.errors) out("error " + e);
    if (u.epoch > highest_epoch) {
      highest_epoch = u.epoch;
      out(fmt::format("epoch {}", highest_epoch));
    }
    for (const auto& [goal, h] : held) {
      if (!u.held.contains(goal)) out(fmt::format("withdrawn {}", goal));
    }
    for (const auto& [goal, h] : u.held) {
      auto it = held.find(goal);
      if (it == held.end() || it->second.role != h.role || it->second.epoch != h.epoch) {
        out(fmt::format("assigned {} {} {} {}", goal, h.role, h.goal_class, h.epoch));
      }
    }
    held = u.held;
    for (const auto& [seq, reason] : u.rejected) out(fmt::format("rejected {} {}", seq, reason));
    if (u.acked) out(fmt::format("acked {}", *u.acked));
  }
};

TestAgent::TestAgent(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TestAgent::~TestAgent() = default;

Result<std::unique_ptr<TestAgent>> TestAgent::create(const Config& config, Output out) {
  if (config.agent_id.empty()) return fail(ErrorCode::kInvalidInput, "agent id: must not be empty");
  if (config.types.empty()) return fail(ErrorCode::kInvalidInput, "types: at least one agent type");
  if (config.lease_ms < 10) return fail(ErrorCode::kInvalidInput, "lease: {} ms is below 10 ms", config.lease_ms);
  if (config.resend_ms < 1) return fail(ErrorCode::kInvalidInput, "resend: {} ms is below 1 ms", config.resend_ms);
  if (auto ok = bridge::prepare_state_dir(config.state_dir); !ok) return std::unexpected(ok.error());
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->out = std::move(out);
  const std::string state_file = bridge::state_path(config.state_dir, config.agent_id + ".outbox.json");
  impl->store = std::make_unique<bridge::FileStateStore>(state_file);
  if (auto ok = impl->store->lock(); !ok) return std::unexpected(ok.error());
  const std::string source = bridge_dds::AgentLink::source_for(config.agent_id);
  const bridge::OutboxOptions options{.resend_after = std::chrono::milliseconds{config.resend_ms}};
  auto box = bridge::Outbox::open(source, *impl->store, options);
  if (!box) return fail(box.error().code, "outbox {}: {}", state_file, box.error().message);
  impl->outbox.emplace(std::move(*box));
  auto link = bridge_dds::AgentLink::create(
      {config.agent_id, config.types, config.lease_ms, config.domain_id, impl->outbox->incarnation()});
  if (!link) return std::unexpected(link.error());
  impl->link = std::move(*link);
  const auto now = std::chrono::duration_cast<std::chrono::milliseconds>(
                       std::chrono::steady_clock::now().time_since_epoch())
                       .count();
  if (auto ok = impl->link->set_state(config.possesses, wire::Pose{config.x, config.y, config.theta},
                                      wire::agent_status::kReady, now);
      !ok) {
    return std::unexpected(ok.error());
  }
  return std::unique_ptr<TestAgent>{new TestAgent{std::move(impl)}};
}

Result<void> TestAgent::handle_line(const std::string& line, std::int64_t now_ms) {
  std::vector<std::string> words;
  for (auto& w : split(line, ' ')) {
    if (!w.empty()) words.push_back(std::move(w));
  }
  if (words.empty()) return {};
  const std::string& verb = words[0];
  if (verb == "achieved" || verb == "failed") {
    if (words.size() != 2) return fail(ErrorCode::kInvalidInput, "{}: expected '{} GOALID'", verb, verb);
    auto g = to_goal(words[1]);
    if (!g) return std::unexpected(g.error());
    if (verb == "achieved") return impl_->send(reorg::GoalAchieved{*g}, now_ms);
    return impl_->send(reorg::GoalFailed{*g}, now_ms);
  }
  if (verb == "event") {
    if (words.size() < 3) return fail(ErrorCode::kInvalidInput, "event: expected 'event CLASS GOALID key=value ...'");
    auto g = to_goal(words[2]);
    if (!g) return std::unexpected(g.error());
    reorg::AppEvent e{reorg::EventClassId{words[1]}, {}, *g};
    for (std::size_t i = 3; i < words.size(); ++i) {
      const auto eq = words[i].find('=');
      if (eq == std::string::npos || eq == 0) {
        return fail(ErrorCode::kInvalidInput, "event parameter '{}': expected key=value", words[i]);
      }
      e.params[words[i].substr(0, eq)] = to_value(words[i].substr(eq + 1));
    }
    return impl_->send(std::move(e), now_ms);
  }
  if (verb == "pose") {
    if (words.size() != 3 && words.size() != 4) return fail(ErrorCode::kInvalidInput, "pose: expected 'pose X Y [THETA]'");
    std::string text = words[1] + "," + words[2] + (words.size() == 4 ? "," + words[3] : std::string{});
    auto p = parse_pose(text);
    if (!p) return std::unexpected(p.error());
    Config& c = impl_->config;
    c.x = (*p)[0];
    c.y = (*p)[1];
    c.theta = (*p)[2];
    return impl_->link->set_state(c.possesses, wire::Pose{c.x, c.y, c.theta}, wire::agent_status::kReady, now_ms);
  }
  return fail(ErrorCode::kInvalidInput, "unknown command '{}' (event, achieved, failed, pose)", verb);
}

Result<void> TestAgent::poll(std::int64_t now_ms) {
  Impl& n = *impl_;
  auto u = n.link->poll(now_ms);
  if (!u) return std::unexpected(u.error());
  n.report(*u);
  n.take_acks(*u);
  return n.send_due(now_ms);
}

std::uint64_t TestAgent::incarnation() const { return impl_->outbox->incarnation(); }

}  // namespace cadre::test_agent
