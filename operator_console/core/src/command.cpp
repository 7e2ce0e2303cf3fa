#include "cadre/console/command.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include <fmt/ranges.h>

namespace cadre::console {

namespace {

struct Usage {
  std::string_view name;
  std::string_view usage;
  std::string_view what;
};

// One table: the help text, the completion list and the error messages come from it.
constexpr Usage kUsages[] = {
    {"monitor", "monitor x,y x,y x,y ... | monitor rect X0 Y0 X1 Y1", "task the team to monitor an area"},
    {"identify", "identify OBJECT ied|inert", "answer a pending identification request"},
    {"agents", "agents", "the agents, their pose, status and goals"},
    {"goals", "goals", "the goal tree with each goal's state"},
    {"assignments", "assignments", "who plays which role for which goal"},
    {"objects", "objects", "the suspicious objects and their classification"},
    {"events", "events", "what happened (agent lost, reorganized, object found, ...)"},
    {"map", "map", "the monitored area with subareas, robots and objects"},
    {"status", "status", "replicas, primary, commands in flight"},
    {"possesses", "possesses AGENT CAPABILITY VALUE", "set an agent's capability level (VALUE in [0, 1])"},
    {"decommission", "decommission AGENT", "take an agent out of the organization"},
    {"readmit", "readmit AGENT", "take a decommissioned agent back"},
    {"pin", "pin GOAL AGENT", "this goal only to this agent"},
    {"unpin", "unpin GOAL", "remove a pin"},
    {"forbid", "forbid ROLE AGENT", "never assign this role to this agent"},
    {"allow", "allow ROLE AGENT", "lift a forbid"},
    {"achieved", "achieved GOAL", "report a goal achieved"},
    {"failed", "failed GOAL", "report a goal failed"},
    {"reorganize", "reorganize [full|partial]", "reorganize now (default full)"},
    {"replica", "replica add|promote|remove NAME",
     "change the service's Raft cluster: add a replica started with --join (as a spare), promote it to voter, or remove one"},
    {"wait", "wait CLASS [COUNT] | wait achieved CLASS [COUNT] | wait request [OBJECT] | wait objects COUNT | wait event TEXT... [within MS]",
     "scripts: wait until COUNT (default 1) goals of CLASS are active / achieved, a request for OBJECT (any) is pending, COUNT objects are known, or an event containing TEXT happens (within MS, else --wait-ms)"},
    {"answer", "answer OBJECT|next ied|inert [within MS]",
     "scripts: wait for OBJECT's identification request (next: any), then answer it like identify"},
    {"autoanswer", "autoanswer ied|inert [near X,Y [RADIUS]] | autoanswer off",
     "scripts: answer every request (near: for objects within RADIUS m, default 1, of X,Y) as it comes; rules in order, the first match answers; off drops them"},
    {"sleep", "sleep MS", "pause, following the team (at most 600000 ms)"},
    {"live", "live on|off", "redraw the live view on every change, or not"},
    {"help", "help [COMMAND]", "this list, or one command"},
    {"quit", "quit", "leave the console"},
};

const Usage* usage_of(std::string_view name) {
  for (const auto& u : kUsages) {
    if (u.name == name) return &u;
  }
  return nullptr;
}

std::unexpected<Error> bad(std::string_view verb, std::string_view what) {
  const Usage* u = usage_of(verb);
  return fail(ErrorCode::kInvalidInput, "{}: {}; expected '{}'", verb, what, u != nullptr ? u->usage : verb);
}

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == '\n')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r' && line[i] != '\n') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::optional<double> to_double(std::string_view s) {
  if (s.empty()) return std::nullopt;
  if (s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc{} || p != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<std::uint64_t> to_u64(std::string_view s) {
  if (s.empty()) return std::nullopt;
  if (s.front() == '#') s.remove_prefix(1);  // goals are shown as #7
  std::uint64_t v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc{} || p != end) return std::nullopt;
  return v;
}

// A printable word: what a shown id can be (ids have no control characters, at most 256 bytes).
bool is_id(std::string_view s) {
  if (s.empty() || s.size() > 256) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u >= 0x21 && u != 0x7f;
  });
}

std::string shown(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  if (s.size() > 40) out += "...";
  return out;
}

Result<std::uint64_t> goal_arg(std::string_view verb, std::string_view w) {
  auto g = to_u64(w);
  if (!g || *g == 0) return bad(verb, "goal '" + shown(w) + "' is not a goal id (a number >= 1)");
  return *g;
}

Result<std::string> id_arg(std::string_view verb, std::string_view what, std::string_view w) {
  if (!is_id(w)) return bad(verb, std::string{what} + " '" + shown(w) + "' is not an id");
  return std::string{w};
}

Result<reorg::Polygon> polygon_arg(const std::vector<std::string_view>& w) {
  reorg::Polygon poly;
  if (w.size() >= 2 && w[1] == "rect") {
    if (w.size() != 6) return bad("monitor", "malformed rectangle: 'rect' takes four numbers");
    double v[4];
    for (std::size_t i = 0; i < 4; ++i) {
      auto d = to_double(w[2 + i]);
      if (!d) return bad("monitor", "malformed rectangle: '" + shown(w[2 + i]) + "' is not a number");
      v[i] = *d;
    }
    const double x0 = std::min(v[0], v[2]), x1 = std::max(v[0], v[2]);
    const double y0 = std::min(v[1], v[3]), y1 = std::max(v[1], v[3]);
    if (!(x1 > x0) || !(y1 > y0)) return bad("monitor", "malformed rectangle: it has no area");
    return reorg::Polygon{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  }
  // Points as "x,y x,y ..." (also "x,y;x,y;..." as the test agent writes polygons).
  std::vector<std::string_view> pts;
  for (std::size_t i = 1; i < w.size(); ++i) {
    std::string_view rest = w[i];
    while (!rest.empty()) {
      const auto semi = rest.find(';');
      const auto part = rest.substr(0, semi);
      if (!part.empty()) pts.push_back(part);
      if (semi == std::string_view::npos) break;
      rest.remove_prefix(semi + 1);
    }
  }
  if (pts.size() > 4096) return bad("monitor", "malformed polygon: more than 4096 points");
  for (auto p : pts) {
    const auto comma = p.find(',');
    if (comma == std::string_view::npos) return bad("monitor", "malformed polygon: point '" + shown(p) + "' is not x,y");
    auto x = to_double(p.substr(0, comma));
    auto y = to_double(p.substr(comma + 1));
    if (!x || !y) return bad("monitor", "malformed polygon: point '" + shown(p) + "' is not x,y");
    poly.push_back({*x, *y});
  }
  std::set<reorg::Point> distinct(poly.begin(), poly.end());
  if (distinct.size() < 3) {
    return bad("monitor", "malformed polygon: " + std::to_string(distinct.size()) + " distinct points (at least 3)");
  }
  double area2 = 0;  // shoelace: a degenerate (collinear) polygon has no area
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    area2 += a.x * b.y - b.x * a.y;
  }
  if (!std::isfinite(area2) || area2 == 0.0) return bad("monitor", "malformed polygon: its points are collinear");
  return poly;
}

}  // namespace

std::string_view to_string(View v) {
  switch (v) {
    case View::kAgents: return "agents";
    case View::kGoals: return "goals";
    case View::kAssignments: return "assignments";
    case View::kObjects: return "objects";
    case View::kEvents: return "events";
    case View::kMap: return "map";
    case View::kStatus: return "status";
  }
  return "status";
}

Result<Command> parse_command(std::string_view line) {
  const auto w = words_of(line);
  if (w.empty() || w[0].front() == '#') return EmptyCmd{};
  const std::string_view verb = w[0];
  const std::size_t args = w.size() - 1;
  auto arity = [&](std::size_t n) -> Result<void> {
    if (args == n) return {};
    return bad(verb, args < n ? "too few arguments" : "too many arguments");
  };
  static const std::map<std::string_view, View> kViews = {
      {"agents", View::kAgents}, {"goals", View::kGoals},   {"assignments", View::kAssignments},
      {"objects", View::kObjects}, {"events", View::kEvents}, {"map", View::kMap},
      {"status", View::kStatus}};
  if (auto v = kViews.find(verb); v != kViews.end()) {
    if (auto ok = arity(0); !ok) return std::unexpected(ok.error());
    return ShowCmd{v->second};
  }
  if (verb == "monitor") {
    if (args == 0) return bad(verb, "no area");
    auto poly = polygon_arg(w);
    if (!poly) return std::unexpected(poly.error());
    return MonitorCmd{std::move(*poly)};
  }
  if (verb == "identify") {
    if (auto ok = arity(2); !ok) return std::unexpected(ok.error());
    auto obj = id_arg(verb, "object", w[1]);
    if (!obj) return std::unexpected(obj.error());
    if (w[2] != "ied" && w[2] != "inert") return bad(verb, "answer '" + shown(w[2]) + "' is neither ied nor inert");
    return IdentifyCmd{std::move(*obj), w[2] == "ied"};
  }
  if (verb == "possesses") {
    if (auto ok = arity(3); !ok) return std::unexpected(ok.error());
    auto agent = id_arg(verb, "agent", w[1]);
    if (!agent) return std::unexpected(agent.error());
    auto cap = id_arg(verb, "capability", w[2]);
    if (!cap) return std::unexpected(cap.error());
    auto v = to_double(w[3]);
    if (!v || *v < 0.0 || *v > 1.0) return bad(verb, "value '" + shown(w[3]) + "' is not a number in [0, 1]");
    return PossessesCmd{std::move(*agent), std::move(*cap), *v};
  }
  if (verb == "decommission" || verb == "readmit") {
    if (auto ok = arity(1); !ok) return std::unexpected(ok.error());
    auto agent = id_arg(verb, "agent", w[1]);
    if (!agent) return std::unexpected(agent.error());
    if (verb == "decommission") return DecommissionCmd{std::move(*agent)};
    return ReadmitCmd{std::move(*agent)};
  }
  if (verb == "pin") {
    if (args == 3) return bad(verb, "a pin names no role (the service pins a goal to an agent; use forbid ROLE AGENT)");
    if (auto ok = arity(2); !ok) return std::unexpected(ok.error());
    auto g = goal_arg(verb, w[1]);
    if (!g) return std::unexpected(g.error());
    auto agent = id_arg(verb, "agent", w[2]);
    if (!agent) return std::unexpected(agent.error());
    return PinCmd{*g, std::move(*agent)};
  }
  if (verb == "unpin" || verb == "achieved" || verb == "failed") {
    if (auto ok = arity(1); !ok) return std::unexpected(ok.error());
    auto g = goal_arg(verb, w[1]);
    if (!g) return std::unexpected(g.error());
    if (verb == "unpin") return UnpinCmd{*g};
    if (verb == "achieved") return AchievedCmd{*g};
    return FailedCmd{*g};
  }
  if (verb == "forbid" || verb == "allow") {
    if (auto ok = arity(2); !ok) return std::unexpected(ok.error());
    auto role = id_arg(verb, "role", w[1]);
    if (!role) return std::unexpected(role.error());
    auto agent = id_arg(verb, "agent", w[2]);
    if (!agent) return std::unexpected(agent.error());
    if (verb == "forbid") return ForbidCmd{std::move(*role), std::move(*agent)};
    return AllowCmd{std::move(*role), std::move(*agent)};
  }
  if (verb == "reorganize") {
    if (args > 1) return bad(verb, "too many arguments");
    if (args == 0 || w[1] == "full") return ReorganizeCmd{true};
    if (w[1] == "partial") return ReorganizeCmd{false};
    return bad(verb, "mode '" + shown(w[1]) + "' is neither full nor partial");
  }
  if (verb == "replica") {
    if (auto ok = arity(2); !ok) return std::unexpected(ok.error());
    ReplicaCmd r;
    if (w[1] == "add") {
      r.what = ReplicaCmd::What::kAdd;
    } else if (w[1] == "promote") {
      r.what = ReplicaCmd::What::kPromote;
    } else if (w[1] == "remove") {
      r.what = ReplicaCmd::What::kRemove;
    } else {
      return bad(verb, "'" + shown(w[1]) + "' is not add, promote or remove");
    }
    auto name = id_arg(verb, "replica", w[2]);
    if (!name) return std::unexpected(name.error());
    if (name->size() > 64) return bad(verb, "a replica name has at most 64 characters");
    r.replica = std::move(*name);
    return r;
  }
  // `... within MS` at the end of wait and answer: the bound (MS in [1, 3600000]).
  std::vector<std::string_view> rest(w.begin() + 1, w.end());
  std::optional<std::int64_t> within;
  auto take_within = [&]() -> Result<void> {
    if (rest.size() >= 2 && rest[rest.size() - 2] == "within") {
      auto n = to_u64(rest.back());
      if (!n || *n == 0 || *n > 3600000) {
        return bad(verb, "'within " + shown(rest.back()) + "' is not a number of milliseconds in [1, 3600000]");
      }
      within = static_cast<std::int64_t>(*n);
      rest.resize(rest.size() - 2);
    } else if (!rest.empty() && rest.back() == "within") {
      return bad(verb, "'within' needs a number of milliseconds");
    }
    return {};
  };
  auto count_arg = [&](std::string_view word) -> Result<std::size_t> {
    auto n = to_u64(word);
    if (!n || *n == 0 || *n > 100000) return bad(verb, "count '" + shown(word) + "' is not a number in [1, 100000]");
    return static_cast<std::size_t>(*n);
  };
  if (verb == "wait") {
    if (auto ok = take_within(); !ok) return std::unexpected(ok.error());
    if (rest.empty()) return bad(verb, "too few arguments");
    WaitCmd c;
    c.within_ms = within;
    const std::string_view kind = rest[0];
    if (kind == "event") {
      if (rest.size() < 2) return bad(verb, "'wait event' needs the text to look for");
      std::string text;
      for (std::size_t i = 1; i < rest.size(); ++i) text += (i > 1 ? " " : "") + std::string{rest[i]};
      c.what = WaitCmd::What::kEvent;
      c.text = std::move(text);
      return c;
    }
    if (kind == "request") {
      if (rest.size() > 2) return bad(verb, "too many arguments");
      c.what = WaitCmd::What::kRequest;
      if (rest.size() == 2) {
        auto obj = id_arg(verb, "object", rest[1]);
        if (!obj) return std::unexpected(obj.error());
        c.text = std::move(*obj);
      }
      return c;
    }
    if (kind == "objects") {
      if (rest.size() != 2) return bad(verb, rest.size() < 2 ? "'wait objects' needs a count" : "too many arguments");
      auto n = count_arg(rest[1]);
      if (!n) return std::unexpected(n.error());
      c.what = WaitCmd::What::kObjects;
      c.count = *n;
      return c;
    }
    std::size_t first = 0;
    if (kind == "achieved") {
      c.what = WaitCmd::What::kAchieved;
      first = 1;
      if (rest.size() < 2) return bad(verb, "'wait achieved' needs a goal class");
    }
    if (rest.size() > first + 2) return bad(verb, "too many arguments");
    auto cls = id_arg(verb, "goal class", rest[first]);
    if (!cls) return std::unexpected(cls.error());
    c.goal_class = std::move(*cls);
    if (rest.size() == first + 2) {
      auto n = count_arg(rest[first + 1]);
      if (!n) return std::unexpected(n.error());
      c.count = *n;
    }
    return c;
  }
  if (verb == "answer") {
    if (auto ok = take_within(); !ok) return std::unexpected(ok.error());
    if (rest.size() != 2) return bad(verb, rest.size() < 2 ? "too few arguments" : "too many arguments");
    auto obj = id_arg(verb, "object", rest[0]);
    if (!obj) return std::unexpected(obj.error());
    if (rest[1] != "ied" && rest[1] != "inert") return bad(verb, "answer '" + shown(rest[1]) + "' is neither ied nor inert");
    return AnswerCmd{std::move(*obj), rest[1] == "ied", within};
  }
  if (verb == "autoanswer") {
    if (args == 1 && w[1] == "off") return AutoAnswerCmd{.off = true, .ied = false, .near = std::nullopt, .radius_m = 1.0};
    if (args != 1 && args != 3 && args != 4) return bad(verb, args == 0 ? "too few arguments" : "wrong number of arguments");
    if (w[1] != "ied" && w[1] != "inert") return bad(verb, "answer '" + shown(w[1]) + "' is neither ied nor inert");
    AutoAnswerCmd c{.off = false, .ied = w[1] == "ied", .near = std::nullopt, .radius_m = 1.0};
    if (args >= 3) {
      if (w[2] != "near") return bad(verb, "'" + shown(w[2]) + "' is not 'near'");
      const auto comma = w[3].find(',');
      auto x = comma == std::string_view::npos ? std::nullopt : to_double(w[3].substr(0, comma));
      auto y = comma == std::string_view::npos ? std::nullopt : to_double(w[3].substr(comma + 1));
      if (!x || !y) return bad(verb, "point '" + shown(w[3]) + "' is not x,y");
      c.near = reorg::Point{*x, *y};
      if (args == 4) {
        auto r = to_double(w[4]);
        if (!r || *r <= 0.0 || *r > 1e6) return bad(verb, "radius '" + shown(w[4]) + "' is not a distance in (0, 1e6] m");
        c.radius_m = *r;
      }
    }
    return c;
  }
  if (verb == "sleep") {
    if (auto ok = arity(1); !ok) return std::unexpected(ok.error());
    auto n = to_u64(w[1]);
    if (!n || *n > 600000) return bad(verb, "'" + shown(w[1]) + "' is not a number of milliseconds in [0, 600000]");
    return SleepCmd{static_cast<std::int64_t>(*n)};
  }
  if (verb == "live") {
    if (auto ok = arity(1); !ok) return std::unexpected(ok.error());
    if (w[1] != "on" && w[1] != "off") return bad(verb, "'" + shown(w[1]) + "' is neither on nor off");
    return LiveCmd{w[1] == "on"};
  }
  if (verb == "help") {
    if (args > 1) return bad(verb, "too many arguments");
    if (args == 1 && usage_of(w[1]) == nullptr) {
      return fail(ErrorCode::kInvalidInput, "help: unknown command '{}'; expected one of: {}", shown(w[1]),
                  fmt::join(command_names(), ", "));
    }
    return HelpCmd{args == 1 ? std::string{w[1]} : std::string{}};
  }
  if (verb == "quit" || verb == "exit") {
    if (auto ok = arity(0); !ok) return std::unexpected(ok.error());
    return QuitCmd{};
  }
  return fail(ErrorCode::kInvalidInput, "unknown command '{}'; expected one of: {} (help: usage)", shown(verb),
              fmt::join(command_names(), ", "));
}

std::vector<std::string> split_commands(std::string_view text) {
  std::vector<std::string> out;
  while (true) {
    const auto semi = text.find(';');
    auto piece = text.substr(0, semi);
    const auto b = piece.find_first_not_of(" \t\r\n");
    if (b != std::string_view::npos) {
      const auto e = piece.find_last_not_of(" \t\r\n");
      out.emplace_back(piece.substr(b, e - b + 1));
    }
    if (semi == std::string_view::npos) break;
    text.remove_prefix(semi + 1);
  }
  return out;
}

const std::vector<std::string>& command_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& u : kUsages) v.emplace_back(u.name);
    std::sort(v.begin(), v.end());
    return v;
  }();
  return names;
}

Result<std::string> help_text(std::string_view topic) {
  if (!topic.empty()) {
    const Usage* u = usage_of(topic);
    if (u == nullptr) {
      return fail(ErrorCode::kInvalidInput, "help: unknown command '{}'; expected one of: {}", shown(topic),
                  fmt::join(command_names(), ", "));
    }
    return fmt::format("{}\n  {}\n", u->usage, u->what);
  }
  std::string out = "commands:\n";
  for (const auto& u : kUsages) out += fmt::format("  {:<52} {}\n", u.usage, u.what);
  out += "Several commands on one line: separate them with ';'. Goals are numbers (#7 or 7).\n";
  return out;
}

bool is_sent(const Command& c) {
  return std::holds_alternative<MonitorCmd>(c) || std::holds_alternative<IdentifyCmd>(c) ||
         std::holds_alternative<PossessesCmd>(c) || std::holds_alternative<DecommissionCmd>(c) ||
         std::holds_alternative<ReadmitCmd>(c) || std::holds_alternative<PinCmd>(c) ||
         std::holds_alternative<UnpinCmd>(c) || std::holds_alternative<ForbidCmd>(c) ||
         std::holds_alternative<AllowCmd>(c) || std::holds_alternative<AchievedCmd>(c) ||
         std::holds_alternative<FailedCmd>(c) || std::holds_alternative<ReorganizeCmd>(c) ||
         std::holds_alternative<ReplicaCmd>(c);
}

}  // namespace cadre::console
