#include "cadre/console/views.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

namespace cadre::console {

namespace {

using nlohmann::json;

std::string table(const std::vector<std::string>& head, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> w(head.size());
  for (std::size_t i = 0; i < head.size(); ++i) w[i] = head[i].size();
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size() && i < w.size(); ++i) w[i] = std::max(w[i], r[i].size());
  }
  auto line = [&](const std::vector<std::string>& r) {
    std::string s;
    for (std::size_t i = 0; i < head.size(); ++i) {
      const std::string cell = i < r.size() ? r[i] : "";
      if (i + 1 == head.size()) {
        s += cell;
      } else {
        s += cell + std::string(w[i] - cell.size() + 2, ' ');
      }
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s + "\n";
  };
  std::string out = line(head);
  for (const auto& r : rows) out += line(r);
  return out;
}

std::string fixed(double v) { return fmt::format("{:.1f}", v); }

std::string params_text(const reorg::Params& p) {
  std::vector<std::string> parts;
  for (const auto& [k, v] : p) parts.push_back(k + "=" + short_value(v));
  return fmt::format("{}", fmt::join(parts, " "));
}

json value_json(const reorg::Value& v) {
  return std::visit(
      [](const auto& x) -> json {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, reorg::Point>) {
          return json::array({x.x, x.y});
        } else if constexpr (std::is_same_v<T, reorg::Polygon>) {
          json a = json::array();
          for (const auto& p : x) a.push_back(json::array({p.x, p.y}));
          return a;
        } else {
          return json(x);
        }
      },
      v);
}

json params_json(const reorg::Params& p) {
  json o = json::object();
  for (const auto& [k, v] : p) o[k] = value_json(v);
  return o;
}

std::string holder_of(const Model& m, std::uint64_t goal) {
  auto it = m.assignments().find(goal);
  if (it == m.assignments().end()) return "";
  return it->second.assignment.agent.value() + " (" + it->second.assignment.role.value() + ")";
}

std::string potential_text(reorg::Score s) { return fmt::format("{:.2f}", static_cast<double>(s) / 1e6); }

std::string status_text(const AgentInfo& a) {
  if (!a.alive) return "lost";
  std::vector<std::string> bits;
  if ((a.status & 0x01u) != 0) bits.emplace_back("ready");
  if ((a.status & 0x02u) != 0) bits.emplace_back("moving");
  if ((a.status & 0x04u) != 0) bits.emplace_back("estop");
  if ((a.status & 0x08u) != 0) bits.emplace_back("degraded");
  if ((a.status & 0x10u) != 0) bits.emplace_back("leaving");
  if (bits.empty()) return "alive";
  return fmt::format("{}", fmt::join(bits, ","));
}

// --- agents -------------------------------------------------------------------------------------

std::size_t goals_of(const Model& m, const std::string& agent) {
  std::size_t n = 0;
  for (const auto& [g, a] : m.assignments()) n += a.assignment.agent.value() == agent ? 1u : 0u;
  return n;
}

std::string agents_text(const Model& m) {
  if (m.agents().empty()) return "no agents\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& [id, a] : m.agents()) {
    std::vector<std::string> caps;
    for (const auto& [c, v] : a.possesses) caps.push_back(fmt::format("{}={:g}", c, v));
    rows.push_back({id + (id == m.agent_id() ? " (this console)" : ""), fmt::format("{}", fmt::join(a.types, ",")),
                    status_text(a), fmt::format("({}, {})", fixed(a.pose.x), fixed(a.pose.y)),
                    std::to_string(goals_of(m, id)), fmt::format("{}", fmt::join(caps, " "))});
  }
  return table({"AGENT", "TYPES", "STATUS", "POSE", "GOALS", "POSSESSES"}, rows);
}

json agents_json(const Model& m) {
  json a = json::array();
  for (const auto& [id, ag] : m.agents()) {
    a.push_back({{"id", id},
                 {"types", ag.types},
                 {"alive", ag.alive},
                 {"status", ag.status},
                 {"pose", {{"x", ag.pose.x}, {"y", ag.pose.y}, {"theta", ag.pose.theta}}},
                 {"goals", goals_of(m, id)},
                 {"possesses", ag.possesses},
                 {"self", id == m.agent_id()}});
  }
  return a;
}

// --- goals --------------------------------------------------------------------------------------

void tree(const Model& m, std::uint64_t goal, const std::string& prefix, bool last, bool root, std::string& out) {
  const auto& g = m.goals().at(goal).goal;
  std::string line = prefix + (root ? "" : (last ? "`- " : "|- "));
  line += fmt::format("#{} {}", goal, g.cls.value());
  const std::string p = params_text(g.params);
  if (!p.empty()) line += " " + p;
  line += fmt::format("  [{}]", reorg::to_string(g.state));
  const std::string h = holder_of(m, goal);
  if (!h.empty()) line += "  " + h;
  out += line + "\n";
  const auto kids = m.children_of(goal);
  const std::string next = root ? "" : prefix + (last ? "   " : "|  ");
  for (std::size_t i = 0; i < kids.size(); ++i) tree(m, kids[i], next, i + 1 == kids.size(), false, out);
}

std::string goals_text(const Model& m) {
  if (m.goals().empty()) return "no goals\n";
  std::string out;
  for (std::uint64_t r : m.children_of(0)) tree(m, r, "", true, true, out);
  return out;
}

json goals_json(const Model& m) {
  json a = json::array();
  for (const auto& [id, g] : m.goals()) {
    auto it = m.assignments().find(id);
    a.push_back({{"id", id},
                 {"class", g.goal.cls.value()},
                 {"state", reorg::to_string(g.goal.state)},
                 {"parent", g.goal.parent ? json(g.goal.parent->value) : json(nullptr)},
                 {"params", params_json(g.goal.params)},
                 {"epoch", g.epoch},
                 {"agent", it == m.assignments().end() ? json(nullptr) : json(it->second.assignment.agent.value())}});
  }
  return a;
}

// --- assignments --------------------------------------------------------------------------------

std::string assignments_text(const Model& m) {
  if (m.assignments().empty()) return "no assignments\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& [g, a] : m.assignments()) {
    rows.push_back({fmt::format("#{}", g), a.goal_class, a.assignment.agent.value(), a.assignment.role.value(),
                    potential_text(a.assignment.potential), params_text(a.params)});
  }
  return table({"GOAL", "CLASS", "AGENT", "ROLE", "POTENTIAL", "PARAMS"}, rows);
}

json assignments_json(const Model& m) {
  json a = json::array();
  for (const auto& [g, as] : m.assignments()) {
    a.push_back({{"goal", g},
                 {"class", as.goal_class},
                 {"agent", as.assignment.agent.value()},
                 {"role", as.assignment.role.value()},
                 {"potential", static_cast<double>(as.assignment.potential) / 1e6},
                 {"params", params_json(as.params)},
                 {"epoch", as.epoch}});
  }
  return a;
}

// --- objects ------------------------------------------------------------------------------------

std::string objects_text(const Model& m) {
  const auto objs = m.objects();
  const auto reqs = m.requests();
  if (objs.empty()) return "no objects\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& o : objs) {
    std::string req;
    for (const auto& r : reqs) {
      if (r.object == o.id) req = fmt::format("#{} -> {}", r.goal, r.holder.empty() ? "unassigned" : r.holder);
    }
    rows.push_back({o.id, o.position ? fmt::format("({}, {})", fixed(o.position->x), fixed(o.position->y)) : "?",
                    std::string{to_string(o.classification)}, o.state, req});
  }
  std::string out = table({"OBJECT", "POSITION", "CLASS", "STATE", "REQUEST"}, rows);
  for (const auto& r : reqs) out += fmt::format("awaiting your answer: identify {} ied|inert\n", r.object);
  return out;
}

json objects_json(const Model& m) {
  json a = json::array();
  const auto reqs = m.requests();
  for (const auto& o : m.objects()) {
    json req = nullptr;
    for (const auto& r : reqs) {
      if (r.object == o.id) req = {{"goal", r.goal}, {"holder", r.holder}};
    }
    a.push_back({{"id", o.id},
                 {"position", o.position ? json::array({o.position->x, o.position->y}) : json(nullptr)},
                 {"class", to_string(o.classification)},
                 {"state", o.state},
                 {"reported_by", o.reported_by},
                 {"confidence", o.confidence},
                 {"request", req}});
  }
  return a;
}

// --- events -------------------------------------------------------------------------------------

std::vector<const ConsoleEvent*> newest(const Model& m, std::size_t n) {
  std::vector<const ConsoleEvent*> out;
  const auto& ev = m.events();
  const std::size_t from = (n == 0 || ev.size() <= n) ? 0 : ev.size() - n;
  for (std::size_t i = from; i < ev.size(); ++i) out.push_back(&ev[i]);
  return out;
}

std::string event_line(const ConsoleEvent& e) {
  return fmt::format("[{:>8.1f}s] {}\n", static_cast<double>(e.at_ms) / 1000.0, e.text);
}

std::string events_text(const Model& m, std::size_t n) {
  if (m.events().empty()) return "no events\n";
  std::string out;
  for (const auto* e : newest(m, n)) out += event_line(*e);
  return out;
}

json events_json(const Model& m, std::size_t n) {
  json a = json::array();
  for (const auto* e : newest(m, n)) {
    a.push_back({{"n", e->n}, {"at_ms", e->at_ms}, {"kind", to_string(e->kind)}, {"text", e->text}});
  }
  return a;
}

// --- map ----------------------------------------------------------------------------------------

bool inside(const reorg::Polygon& poly, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y > y) != (b.y > y) && x < (b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

const reorg::Polygon* polygon_param(const reorg::Params& p, std::string_view name) {
  auto it = p.find(name);
  if (it == p.end()) return nullptr;
  return std::get_if<reorg::Polygon>(&it->second);
}

struct MapData {
  bool empty = true;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::vector<std::string> rows;  // with the frame
  std::vector<std::string> legend;
};

MapData make_map(const Model& m, int width, int height) {
  MapData d;
  width = std::max(width, 4);
  height = std::max(height, 2);
  std::vector<const reorg::Polygon*> monitored;
  std::vector<std::pair<std::uint64_t, const reorg::Polygon*>> subareas;
  const auto& areas = m.vocabulary().areas;
  auto listed = [](const std::vector<reorg::GoalClassId>& classes, const reorg::GoalClassId& c) {
    return std::find(classes.begin(), classes.end(), c) != classes.end();
  };
  for (const auto& [id, g] : m.goals()) {
    if (!areas) break;
    if (reorg::is_final(g.goal.state) && g.goal.state != reorg::GoalState::kAchieved) continue;
    const reorg::Polygon* area = polygon_param(g.goal.params, areas->area_param);
    if (area == nullptr || area->size() < 3) continue;
    if (listed(areas->monitored, g.goal.cls)) monitored.push_back(area);
    if (listed(areas->subareas, g.goal.cls) && !reorg::is_final(g.goal.state)) subareas.emplace_back(id, area);
  }
  std::vector<const reorg::Polygon*> extent = monitored;
  for (const auto& [id, a] : subareas) extent.push_back(a);
  if (extent.empty()) return d;
  d.empty = false;
  d.x0 = d.x1 = extent[0]->front().x;
  d.y0 = d.y1 = extent[0]->front().y;
  for (const auto* poly : extent) {
    for (const auto& p : *poly) {
      d.x0 = std::min(d.x0, p.x);
      d.x1 = std::max(d.x1, p.x);
      d.y0 = std::min(d.y0, p.y);
      d.y1 = std::max(d.y1, p.y);
    }
  }
  if (!(d.x1 > d.x0)) d.x1 = d.x0 + 1;
  if (!(d.y1 > d.y0)) d.y1 = d.y0 + 1;
  const double cw = (d.x1 - d.x0) / width;
  const double ch = (d.y1 - d.y0) / height;
  std::vector<std::string> grid(static_cast<std::size_t>(height), std::string(static_cast<std::size_t>(width), ' '));
  auto cell = [&](double x, double y) -> std::optional<std::pair<std::size_t, std::size_t>> {
    if (!std::isfinite(x) || !std::isfinite(y) || x < d.x0 || x > d.x1 || y < d.y0 || y > d.y1) return std::nullopt;
    int c = static_cast<int>((x - d.x0) / cw);
    int r = static_cast<int>((d.y1 - y) / ch);
    c = std::clamp(c, 0, width - 1);
    r = std::clamp(r, 0, height - 1);
    return std::pair{static_cast<std::size_t>(r), static_cast<std::size_t>(c)};
  };
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      const double x = d.x0 + (c + 0.5) * cw;
      const double y = d.y1 - (r + 0.5) * ch;
      char ch_ = ' ';
      for (const auto* poly : monitored) {
        if (inside(*poly, x, y)) ch_ = '.';
      }
      for (std::size_t k = 0; k < subareas.size(); ++k) {
        if (inside(*subareas[k].second, x, y)) ch_ = static_cast<char>('a' + k % 26);
      }
      grid[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] = ch_;
    }
  }
  for (std::size_t k = 0; k < subareas.size(); ++k) {
    const auto& g = m.goals().at(subareas[k].first).goal;
    auto it = g.params.find(std::string_view{areas->name_param});
    const std::string name = it != g.params.end() ? " " + short_value(it->second) : "";
    const std::string h = holder_of(m, subareas[k].first);
    d.legend.push_back(fmt::format("{} = #{} {}{} {}", static_cast<char>('a' + k % 26), subareas[k].first,
                                   g.cls.value(), name, h.empty() ? "(unassigned)" : h));
  }
  for (const auto& o : m.objects()) {
    char sym = '*';
    if (o.classification == ObjectClass::kIed) sym = '!';
    if (o.classification == ObjectClass::kInert) sym = 'o';
    if (o.state == "awaiting operator") sym = '?';
    std::string where = "(off map)";
    if (o.position) {
      if (auto c = cell(o.position->x, o.position->y)) {
        grid[c->first][c->second] = sym;
        where = fmt::format("({}, {})", fixed(o.position->x), fixed(o.position->y));
      }
    }
    d.legend.push_back(fmt::format("{} = object {} {} {}", sym, o.id, where, o.state));
  }
  int n = 0;
  for (const auto& [id, a] : m.agents()) {
    // Every agent where it says it is, but a console's agent that announced no pose: this
    // console's own without --pose, another console's (only the console's agent type) at exactly
    // (0, 0, 0), which is what a console without --pose announces.
    const bool self = id == m.agent_id();
    const std::string& console_type = m.vocabulary().agent_type.value();
    const bool a_console = !console_type.empty() && a.types.size() == 1 && a.types.front() == console_type;
    if ((self && !m.own_pose()) ||
        (!self && a_console && a.pose.x == 0.0 && a.pose.y == 0.0 && a.pose.theta == 0.0)) {
      continue;
    }
    char sym = 'x';
    if (a.alive) {
      sym = n < 9 ? static_cast<char>('1' + n) : static_cast<char>('A' + (n - 9) % 26);
      ++n;
    }
    std::string where = "(off map)";
    if (auto c = cell(a.pose.x, a.pose.y)) {
      grid[c->first][c->second] = sym;
      where = fmt::format("({}, {})", fixed(a.pose.x), fixed(a.pose.y));
    }
    d.legend.push_back(fmt::format("{} = {} {}{}", sym, id, where, a.alive ? "" : " lost"));
  }
  const std::string top = "+" + std::string(static_cast<std::size_t>(width), '-') + "+";
  d.rows.push_back(top);
  for (const auto& r : grid) d.rows.push_back("|" + r + "|");
  d.rows.push_back(top);
  return d;
}

std::string map_text(const Model& m, const ViewOptions& o) {
  const MapData d = make_map(m, o.map_width, o.map_height);
  if (d.empty) return "no monitored area yet (monitor x,y x,y ... | monitor rect X0 Y0 X1 Y1)\n";
  std::string out = fmt::format("y {:g}\n", d.y1);
  for (const auto& r : d.rows) out += r + "\n";
  out += fmt::format("({:g}, {:g}) .. x {:g}\n", d.x0, d.y0, d.x1);
  for (const auto& l : d.legend) out += l + "\n";
  return out;
}

json map_json(const Model& m, const ViewOptions& o) {
  const MapData d = make_map(m, o.map_width, o.map_height);
  if (d.empty) return {{"area", nullptr}};
  return {{"area", {{"x0", d.x0}, {"y0", d.y0}, {"x1", d.x1}, {"y1", d.y1}}}, {"rows", d.rows}, {"legend", d.legend}};
}

// --- status -------------------------------------------------------------------------------------

std::string status_text(const Model& m, const ViewOptions& o) {
  std::string out;
  const auto p = m.primary();
  out += p ? fmt::format("primary: {} (epoch {})\n", p->id, p->epoch) : std::string{"primary: none reachable\n"};
  for (const auto& [id, r] : m.replicas()) {
    out += fmt::format("replica {}: epoch {}{}{}\n", id, r.epoch, r.primary ? ", primary" : "", r.alive ? "" : ", lost");
  }
  if (!o.console_id.empty()) out += fmt::format("console: {}\n", o.console_id);
  out += m.agent_id().empty() ? std::string{"agent: none announced\n"} : fmt::format("agent: {}\n", m.agent_id());
  if (!m.source().empty()) out += fmt::format("organization: {}\n", m.source());
  for (const auto& u : unavailable(m.vocabulary())) out += "unavailable: " + u + "\n";
  out += fmt::format("agents {}, goals {}, assignments {}, objects {}, pending requests {}\n", m.agents().size(),
                     m.goals().size(), m.assignments().size(), m.objects().size(), m.requests().size());
  if (o.in_flight.empty()) {
    out += "commands in flight: none\n";
  } else {
    for (const auto& c : o.in_flight) out += "in flight: " + c + "\n";
  }
  return out;
}

json status_json(const Model& m, const ViewOptions& o) {
  const auto p = m.primary();
  json reps = json::array();
  for (const auto& [id, r] : m.replicas()) {
    reps.push_back({{"id", id}, {"epoch", r.epoch}, {"primary", r.primary}, {"alive", r.alive}});
  }
  return {{"primary", p ? json(p->id) : json(nullptr)},
          {"epoch", m.epoch()},
          {"replicas", reps},
          {"console", o.console_id},
          {"agent", m.agent_id()},
          {"organization", m.source()},
          {"unavailable", unavailable(m.vocabulary())},
          {"counts",
           {{"agents", m.agents().size()},
            {"goals", m.goals().size()},
            {"assignments", m.assignments().size()},
            {"objects", m.objects().size()},
            {"requests", m.requests().size()}}},
          {"in_flight", o.in_flight}};
}

}  // namespace

std::string short_value(const reorg::Value& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, reorg::Point>) {
          return fmt::format("({:g}, {:g})", x.x, x.y);
        } else if constexpr (std::is_same_v<T, reorg::Polygon>) {
          return fmt::format("{}pts", x.size());
        } else if constexpr (std::is_same_v<T, bool>) {
          return x ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::string>) {
          return x;
        } else {
          return fmt::format("{}", x);
        }
      },
      v);
}

std::string render_text(View view, const Model& model, const ViewOptions& options) {
  switch (view) {
    case View::kAgents: return agents_text(model);
    case View::kGoals: return goals_text(model);
    case View::kAssignments: return assignments_text(model);
    case View::kObjects: return objects_text(model);
    case View::kEvents: return events_text(model, options.events);
    case View::kMap: return map_text(model, options);
    case View::kStatus: return status_text(model, options);
  }
  return {};
}

std::string render_json(View view, const Model& model, const ViewOptions& options) {
  json body;
  switch (view) {
    case View::kAgents: body = agents_json(model); break;
    case View::kGoals: body = goals_json(model); break;
    case View::kAssignments: body = assignments_json(model); break;
    case View::kObjects: body = objects_json(model); break;
    case View::kEvents: body = events_json(model, options.events); break;
    case View::kMap: body = map_json(model, options); break;
    case View::kStatus: body = status_json(model, options); break;
  }
  return json{{"view", to_string(view)}, {"data", body}}.dump();
}

std::string render_dashboard(const Model& model, const ViewOptions& options) {
  std::string out;
  const auto p = model.primary();
  out += fmt::format("cadre-console {}  |  {}  |  agents {} alive / {}  |  goals {}  |  assignments {}\n",
                     options.console_id,
                     p ? fmt::format("primary {} epoch {}", p->id, p->epoch) : std::string{"NO PRIMARY REACHABLE"},
                     std::count_if(model.agents().begin(), model.agents().end(),
                                   [](const auto& kv) { return kv.second.alive; }),
                     model.agents().size(), model.goals().size(), model.assignments().size());
  out += map_text(model, options);
  out += "\n" + assignments_text(model);
  const auto reqs = model.requests();
  for (const auto& r : reqs) {
    out += fmt::format(">>> identification requested: {} (goal #{}): identify {} ied|inert\n", r.object, r.goal,
                       r.object);
  }
  out += "\nevents:\n";
  ViewOptions few = options;
  few.events = 8;
  out += events_text(model, few.events);
  return out;
}

}  // namespace cadre::console
