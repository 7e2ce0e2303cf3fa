// cadre-mission-report: the report of one cadre-sim team run (deploy/sim-team.sh), read from its
// run folder after the run:
//   RUN/timeline.tsv  "REAL_MS<TAB>SOURCE<TAB>TEXT": what sim-team.sh saw (the processes' log
//                     lines, the faults, the operator), real ms since the team started; the "sim"
//                     entry "ready: ..." is when cadre-sim's clock started (simulated time 0)
//   RUN/sim.out       cadre-sim's stdout: the status JSON lines (--status-ms; t_ms is simulated)
//   RUN/views.jsonl   optional: cadre-console --json "goals; objects; assignments" at the end
//   RUN/cost.tsv      optional: "NAME<TAB>CPU_MS<TAB>LIFE_MS<TAB>RSS_KB<TAB>PEAK_RSS_KB" per process
// and the world file (ground truth: where the IEDs and inert objects really are).
//
//   cadre-mission-report --world config/worlds/ied-lab.yaml --run-dir /tmp/run --time-scale 3
//       [--timeline] [--jsonl run.jsonl] [--png run.png] [--summary-json summary.json]
//
// Prints the summary (and with --timeline every entry, the world's own events among them: objects
// carried and disposed, robots blocked and freed); --jsonl writes the same timeline as JSON Lines,
// --png a picture of the run (OpenCV), --summary-json the summary as one JSON document. Times
// are simulated seconds unless named real. Exit 0, or 2 on a bad flag or an unreadable input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cadre/sim_world/world_spec.hpp"

namespace {

using nlohmann::json;
using cadre::sim_world::ObjectKind;
using cadre::sim_world::WorldSpec;

struct Entry {
  double real_s = 0.0;   // since the team started
  std::string source;
  std::string text;
};

struct RobotSample {
  double sim_s = 0.0;
  double x = 0.0, y = 0.0;
  bool blocked = false, killed = false, client = true, moving = false;
};

struct ObjectSample {
  std::string state;
  std::string carried_by;
  double x = 0.0, y = 0.0;     // the newest position in this state
  double x0 = 0.0, y0 = 0.0;   // where it entered this state
};

struct Run {
  WorldSpec world;
  double scale = 1.0;
  double ready_real_s = 0.0;                 // simulated time 0
  std::optional<double> monitor_real_s;
  std::vector<Entry> entries;
  std::vector<double> sample_sim_s;
  std::map<std::string, std::vector<RobotSample>> robots;
  std::map<std::string, std::vector<std::pair<double, ObjectSample>>> objects;   // on change
  json goals = json::array(), objects_view = json::array(), assignments = json::array();
  bool have_views = false;
  struct Cost {
    double cpu_ms = 0, life_ms = 0, rss_kb = 0, peak_kb = 0;
  };
  std::map<std::string, Cost> cost;
  std::map<std::string, double> object_born;   // the team's object-N -> simulated s of its first report (summarize)

  [[nodiscard]] double sim_of(double real_s) const { return (real_s - ready_real_s) * scale; }
  [[nodiscard]] double real_of(double sim_s) const { return ready_real_s + sim_s / scale; }
};

bool starts_with(const std::string& s, std::string_view p) { return s.rfind(p, 0) == 0; }

std::optional<std::string> read_text(const std::string& path) {
  std::ifstream f{path};
  if (!f) return std::nullopt;
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss{text};
  std::string l;
  while (std::getline(ss, l)) out.push_back(l);
  return out;
}

bool is_robot(const Run& r, const std::string& id) {
  return std::any_of(r.world.robots.begin(), r.world.robots.end(), [&](const auto& s) { return s.id == id; });
}

// --- loading ------------------------------------------------------------------------------------

bool load(Run& r, const std::string& dir) {
  auto tl = read_text(dir + "/timeline.tsv");
  if (!tl) {
    fmt::print(stderr, "cadre-mission-report: cannot read {}/timeline.tsv\n", dir);
    return false;
  }
  for (const auto& l : lines_of(*tl)) {
    const auto a = l.find('\t');
    const auto b = a == std::string::npos ? a : l.find('\t', a + 1);
    if (b == std::string::npos) continue;
    Entry e;
    e.real_s = std::atof(l.substr(0, a).c_str()) / 1000.0;
    e.source = l.substr(a + 1, b - a - 1);
    e.text = l.substr(b + 1);
    if (e.source == "sim" && starts_with(e.text, "ready")) r.ready_real_s = e.real_s;
    if (e.source == "operator" && starts_with(e.text, "monitor") && !r.monitor_real_s) r.monitor_real_s = e.real_s;
    r.entries.push_back(std::move(e));
  }
  auto so = read_text(dir + "/sim.out");
  if (!so) {
    fmt::print(stderr, "cadre-mission-report: cannot read {}/sim.out\n", dir);
    return false;
  }
  std::map<std::string, ObjectSample> last;
  for (const auto& l : lines_of(*so)) {
    if (l.empty() || l.front() != '{') continue;
    json j = json::parse(l, nullptr, false);
    if (j.is_discarded() || !j.contains("t_ms")) continue;
    const double t = j["t_ms"].get<double>() / 1000.0;
    r.sample_sim_s.push_back(t);
    for (const auto& rb : j.value("robots", json::array())) {
      RobotSample s;
      s.sim_s = t;
      s.x = rb.value("x", 0.0);
      s.y = rb.value("y", 0.0);
      s.blocked = rb.value("blocked", false);
      s.killed = rb.value("killed", false);
      if (rb.contains("base") && rb["base"].is_object()) {
        const auto& b = rb["base"];
        s.client = b.value("client", false);
        s.moving = std::abs(b.value("v_mm_s", 0.0)) > 10.0 || std::abs(b.value("w_rad_s", 0.0)) > 0.05;
      }
      r.robots[rb.value("id", std::string{})].push_back(s);
    }
    for (const auto& o : j.value("objects", json::array())) {
      ObjectSample s;
      s.state = o.value("state", std::string{});
      s.carried_by = o["carried_by"].is_string() ? o["carried_by"].get<std::string>() : "";
      s.x = o.value("x", 0.0);
      s.y = o.value("y", 0.0);
      s.x0 = s.x;
      s.y0 = s.y;
      const std::string id = o.value("id", std::string{});
      auto it = last.find(id);
      if (it == last.end() || it->second.state != s.state || it->second.carried_by != s.carried_by) {
        r.objects[id].emplace_back(t, s);
      } else if (!r.objects[id].empty()) {
        r.objects[id].back().second.x = s.x;   // keep the newest position of the current state
        r.objects[id].back().second.y = s.y;
      }
      last[id] = s;
    }
  }
  if (auto v = read_text(dir + "/views.jsonl")) {
    for (const auto& l : lines_of(*v)) {
      json j = json::parse(l, nullptr, false);
      if (j.is_discarded() || !j.contains("view")) continue;
      const std::string view = j["view"].get<std::string>();
      if (view == "goals") r.goals = j["data"], r.have_views = true;
      if (view == "objects") r.objects_view = j["data"];
      if (view == "assignments") r.assignments = j["data"];
    }
  }
  if (auto c = read_text(dir + "/cost.tsv")) {
    for (const auto& l : lines_of(*c)) {
      std::stringstream ss{l};
      std::string name;
      Run::Cost k;
      if (std::getline(ss, name, '\t') && (ss >> k.cpu_ms >> k.life_ms >> k.rss_kb >> k.peak_kb)) r.cost[name] = k;
    }
  }
  return true;
}

// --- the summary --------------------------------------------------------------------------------

// Where world object `id` was at simulated time t (carried objects move), not disposed: or nullopt.
std::optional<std::pair<double, double>> where_at(const Run& r, const cadre::sim_world::ObjectSpec& o, double t) {
  std::pair<double, double> p{o.position.x(), o.position.y()};
  if (auto it = r.objects.find(o.id); it != r.objects.end()) {
    for (const auto& [at, st] : it->second) {
      if (at > t) break;
      if (st.state == "disposed") return std::nullopt;
    }
    // Positions between state changes: the robots' samples hold them; the carrier's track gives it.
    for (const auto& [at, st] : it->second) {
      if (at > t) break;
      p = {st.x, st.y};
      if (st.state == "carried" && !st.carried_by.empty()) {
        if (auto rb = r.robots.find(st.carried_by); rb != r.robots.end()) {
          for (const auto& s : rb->second) {
            if (s.sim_s > t) break;
            if (s.sim_s >= at) p = {s.x, s.y};
          }
        }
      }
    }
  }
  return p;
}

// The world object (any kind) nearest to (x, y) within `gate` metres, where it was at simulated
// time t (its start position when t is unknown), or "".
std::string physical_object(const Run& r, double x, double y, double gate, std::optional<double> t = std::nullopt) {
  std::string best;
  double d_best = gate;
  for (const auto& o : r.world.objects) {
    const auto p = t ? where_at(r, o, *t) : std::optional{std::pair{o.position.x(), o.position.y()}};
    if (!p) continue;
    const double d = std::hypot(p->first - x, p->second - y);
    if (d <= d_best) best = o.id, d_best = d;
  }
  return best;
}

std::optional<std::pair<double, double>> point_param(const json& params, const char* key) {
  if (!params.contains(key) || !params[key].is_array() || params[key].size() != 2) return std::nullopt;
  return std::pair{params[key][0].get<double>(), params[key][1].get<double>()};
}

// Union length of [a, b) intervals.
double union_length(std::vector<std::pair<double, double>> v) {
  std::sort(v.begin(), v.end());
  double total = 0.0, lo = 0.0, hi = -1.0;
  for (const auto& [a, b] : v) {
    if (a > hi) {
      if (hi > lo) total += hi - lo;
      lo = a, hi = b;
    } else {
      hi = std::max(hi, b);
    }
  }
  if (hi > lo) total += hi - lo;
  return total;
}

json summarize(Run& r) {
  json s;
  const double end_real = r.entries.empty() ? 0.0 : r.entries.back().real_s;
  const double end_sim = r.sample_sim_s.empty() ? 0.0 : r.sample_sim_s.back();
  const double monitor_sim = r.monitor_real_s ? r.sim_of(*r.monitor_real_s) : 0.0;
  s["world"] = r.world.name;
  s["time_scale"] = r.scale;
  s["sim_s"] = end_sim;
  s["real_s"] = end_real;
  s["sim_started_real_s"] = r.ready_real_s;

  // IEDs: disposed (the simulator's ground truth) and when.
  int ieds = 0, disposed = 0;
  std::optional<double> all_sim;
  json per = json::array();
  for (const auto& o : r.world.objects) {
    if (o.kind != ObjectKind::kIed) continue;
    ++ieds;
    std::optional<double> at;
    if (auto it = r.objects.find(o.id); it != r.objects.end()) {
      for (const auto& [t, st] : it->second) {
        if (st.state == "disposed") {
          at = t;
          break;
        }
      }
    }
    if (at) {
      ++disposed;
      all_sim = std::max(all_sim.value_or(0.0), *at);
    }
    per.push_back({{"id", o.id}, {"disposed_sim_s", at ? json(*at) : json(nullptr)}});
  }
  s["ieds"] = {{"present", ieds}, {"disposed", disposed}, {"each", per}};
  if (all_sim && disposed == ieds) {
    s["all_disposed"] = {{"sim_s_after_monitor", *all_sim - monitor_sim},
                         {"real_s_after_monitor", r.real_of(*all_sim) - r.monitor_real_s.value_or(0.0)},
                         {"real_s_after_team_start", r.real_of(*all_sim)}};
  } else {
    s["all_disposed"] = nullptr;
  }

  // Object reports: raised by the bridges, received by the service (every replica logs each one:
  // counted once by key), new objects and merged duplicates.
  // A report is told apart by its key and position (a bridge's keys are not unique across its role
  // instances), the object it became by "new object object-N".
  static const std::regex report_re{
      R"(^object report '([^']+)' of bridge/([^ ]+) at (\([^)]*\)).*(?:: new object (object-[0-9]+)|: (merged))$)"};
  static const std::regex merged_re{R"(is (object-[0-9]+) .*: merged$)"};
  static const std::regex event_re{R"(^event ([0-9]+) identify on goal)"};
  std::map<std::string, std::string> report_kind;   // key + position -> "new" | "merged"
  std::map<std::string, int> received_from, raised_by;
  std::set<std::pair<std::string, std::string>> raised_seen;   // (robot, event seq)
  for (const auto& e : r.entries) {
    std::smatch m;
    if (std::regex_search(e.text, m, report_re)) {
      // A report that names a table id ("names object-N: it is there now": the defuser saying where
      // it holds or dropped the IED) is no duplicate of a sighting: counted apart.
      const bool named = e.text.find(" names object-") != std::string::npos;
      if (report_kind.emplace(m[1].str() + m[3].str(), named ? "named" : m[5].matched ? "merged" : "new").second) {
        ++received_from[m[2].str()];
      }
      if (m[4].matched && !r.object_born.contains(m[4].str())) r.object_born[m[4].str()] = r.sim_of(e.real_s);
    } else if (is_robot(r, e.source) && std::regex_search(e.text, m, event_re)) {
      if (raised_seen.emplace(e.source, m[1].str()).second) ++raised_by[e.source];
    }
  }
  int merged = 0, fresh = 0, named = 0, raised = 0;
  for (const auto& [k, v] : report_kind) (v == "merged" ? merged : v == "named" ? named : fresh)++;
  for (const auto& [k, v] : raised_by) raised += v;
  s["reports"] = {{"raised", raised}, {"received", static_cast<int>(report_kind.size())}, {"new_objects", fresh},
                  {"merged", merged}, {"named", named}};

  // IdentifyObject goals per physical object (from the service's goals, matched to the world).
  json identify = json::object();
  int phantom = 0, identify_goals = 0, max_per = 0;
  for (const auto& o : r.world.objects) identify[o.id] = 0;
  json lost = json::array();
  for (const auto& g : r.goals) {
    const std::string cls = g.value("class", std::string{});
    const std::string state = g.value("state", std::string{});
    if (cls == "IdentifyObject") {
      ++identify_goals;
      const auto p = point_param(g["params"], "position");
      // Matched where the objects were when the report that made this object came in.
      std::optional<double> born;
      if (g["params"].contains("object") && g["params"]["object"].is_string()) {
        if (auto b = r.object_born.find(g["params"]["object"].get<std::string>()); b != r.object_born.end()) born = b->second;
      }
      const std::string phys = p ? physical_object(r, p->first, p->second, 2.0, born) : "";
      if (phys.empty()) {
        ++phantom;
      } else {
        identify[phys] = identify[phys].get<int>() + 1;
        max_per = std::max(max_per, identify[phys].get<int>());
      }
    }
    // A goal lost: a leaf the team should pursue that, at the end, is active with no agent, or failed.
    const bool leaf = cls == "MachineIdentification" || cls == "HumanIdentification" || cls == "DefuseIED" ||
                      cls == "PatrolArea" || cls == "DivideArea" || cls == "InteractWithUser";
    if (leaf && ((state == "active" && g["agent"].is_null()) || state == "failed")) {
      lost.push_back({{"goal", g.value("id", 0)}, {"class", cls}, {"state", state}});
    }
  }
  // A report raised by a bridge that never reached the service is a goal lost too (the killed
  // bridge's unacknowledged ones wait in its outbox: listed, not counted).
  json undelivered = json::object();
  for (const auto& [robot, n] : raised_by) {
    const int got = received_from.contains(robot) ? received_from.at(robot) : 0;
    if (n > got) undelivered[robot] = n - got;
  }
  std::set<std::string> killed_bridges;
  static const std::regex kill_re{R"(^kill -9 ([^ ']+)'s bridge)"};
  for (const auto& e : r.entries) {
    std::smatch m;
    if (e.source == "fault" && std::regex_search(e.text, m, kill_re)) killed_bridges.insert(m[1].str());
  }
  for (const auto& [robot, n] : undelivered.items()) {
    if (!killed_bridges.contains(robot)) lost.push_back({{"reports_undelivered", robot}, {"count", n}});
  }
  s["identify_goals"] = {{"total", identify_goals}, {"per_object", identify}, {"without_object", phantom},
                         {"max_per_object", max_per}, {"known", r.have_views}};
  s["goals_lost"] = static_cast<int>(lost.size());
  s["goals_lost_detail"] = lost;
  s["reports_waiting_in_killed_outboxes"] = undelivered;

  // Inert objects identified: the service's objects classified inert, matched to the world.
  std::set<std::string> inert_found;
  int inert = 0;
  for (const auto& o : r.world.objects) inert += o.kind == ObjectKind::kInert ? 1 : 0;
  for (const auto& o : r.objects_view) {
    if (o.value("class", std::string{}) != "inert") continue;
    const auto p = point_param(o, "position");
    if (!p) continue;
    const std::string phys = physical_object(r, p->first, p->second, 2.0);
    for (const auto& w : r.world.objects) {
      if (w.id == phys && w.kind == ObjectKind::kInert) inert_found.insert(phys);
    }
  }
  // Without the console's view: the machine identifications that said inert (bridge logs).
  int inert_identified = static_cast<int>(inert_found.size());
  if (!r.have_views) {
    inert_identified = 0;
    for (const auto& e : r.entries) {
      if (is_robot(r, e.source) && starts_with(e.text, "achieved goal") && e.text.find("(inert") != std::string::npos) ++inert_identified;
    }
    inert_identified = std::min(inert_identified, inert);
  }
  s["inert"] = {{"present", inert}, {"identified", inert_identified}, {"from", r.have_views ? "objects view" : "bridge logs"}};

  // Faults and the team's reaction: the first goal started by another robot (a patroller's kill, a
  // black camera) or the next leader (the leader replica's kill).
  json faults = json::array();
  for (std::size_t i = 0; i < r.entries.size(); ++i) {
    const Entry& f = r.entries[i];
    if (f.source != "fault") continue;
    std::string robot;
    if (std::smatch m; std::regex_search(f.text, m, std::regex{R"(^(?:kill -9 |blackout: )([^ ']+)')"})) robot = m[1].str();
    const bool leader = f.text.find("leader replica") != std::string::npos;
    const bool needs = leader || !robot.empty();
    json j = {{"fault", f.text}, {"real_s", f.real_s}, {"sim_s", r.sim_of(f.real_s)}};
    if (needs) {
      for (std::size_t k = i + 1; k < r.entries.size(); ++k) {
        const Entry& e = r.entries[k];
        const bool hit = leader ? e.text.find("is leader in term") != std::string::npos
                                : (is_robot(r, e.source) && e.source != robot && starts_with(e.text, "started goal"));
        if (hit) {
          j["reaction"] = fmt::format("[{}] {}", e.source, e.text);
          j["latency_real_s"] = e.real_s - f.real_s;
          j["latency_sim_s"] = (e.real_s - f.real_s) * r.scale;
          break;
        }
      }
      if (!j.contains("reaction")) j["reaction"] = nullptr;
    }
    faults.push_back(j);
  }
  s["faults"] = faults;

  // Where each robot's time went: its roles (the bridge's started .. stopped/achieved/failed goal
  // lines), and from the simulator: driving, standing, blocked (longest run), no base client.
  static const std::regex start_re{R"(^started goal ([0-9]+) \(([^)]+)\))"};
  static const std::regex end_re{R"(^(?:stopped|achieved|failed) goal ([0-9]+))"};
  json robots = json::object();
  double longest_blocked = 0.0;
  for (const auto& spec : r.world.robots) {
    std::map<std::string, std::pair<double, std::string>> open;   // goal -> (start real, role)
    std::map<std::string, std::vector<std::pair<double, double>>> spans;
    for (const auto& e : r.entries) {
      if (e.source != spec.id) continue;
      std::smatch m;
      if (std::regex_search(e.text, m, start_re)) {
        open[m[1].str()] = {e.real_s, m[2].str()};
      } else if (std::regex_search(e.text, m, end_re)) {
        if (auto it = open.find(m[1].str()); it != open.end()) {
          spans[it->second.second].emplace_back(it->second.first, e.real_s);
          open.erase(it);
        }
      }
    }
    double end_of_life = end_real;
    if (killed_bridges.contains(spec.id)) {
      for (const auto& e : r.entries) {
        if (e.source == "fault" && e.text.find("kill -9 " + spec.id + "'s") == 0) end_of_life = e.real_s;
      }
    }
    for (const auto& [g, o] : open) spans[o.second].emplace_back(o.first, end_of_life);
    json roles = json::object();
    for (const auto& [role, v] : spans) roles[role] = std::round(union_length(v) * r.scale);
    double driving = 0, still = 0, blocked = 0, longest = 0, run = 0, offline = 0;
    const auto it = r.robots.find(spec.id);
    if (it != r.robots.end()) {
      const auto& v = it->second;
      for (std::size_t k = 1; k < v.size(); ++k) {
        const double dt = v[k].sim_s - v[k - 1].sim_s;
        const auto& a = v[k - 1];
        if (!a.client || a.killed) {
          offline += dt;
        } else if (a.moving) {
          driving += dt;
        } else {
          still += dt;
        }
        // Blocked: held at an obstacle while driven (the simulator's flag stays set on a robot that
        // stopped there until it moves again: not counted while it is not driven).
        if (a.blocked && a.moving && a.client && !a.killed) {
          blocked += dt;
          run += dt;
          longest = std::max(longest, run);
        } else {
          run = 0;
        }
      }
    }
    longest_blocked = std::max(longest_blocked, longest);
    json rj = {{"roles_sim_s", roles},          {"driving_sim_s", std::round(driving)},
               {"still_sim_s", std::round(still)}, {"blocked_sim_s", std::round(blocked)},
               {"longest_blocked_sim_s", longest}, {"no_base_client_sim_s", std::round(offline)}};
    if (auto c = r.cost.find(spec.id); c != r.cost.end()) {
      rj["cpu_percent"] = c->second.life_ms > 0 ? 100.0 * c->second.cpu_ms / c->second.life_ms : 0.0;
      rj["cpu_s"] = c->second.cpu_ms / 1000.0;
      rj["rss_mb"] = c->second.rss_kb / 1024.0;
      rj["peak_rss_mb"] = c->second.peak_kb / 1024.0;
    }
    robots[spec.id] = rj;
  }
  s["robots"] = robots;
  s["longest_blocked_sim_s"] = longest_blocked;
  json procs = json::object();
  for (const auto& [name, c] : r.cost) {
    procs[name] = {{"cpu_percent", c.life_ms > 0 ? 100.0 * c.cpu_ms / c.life_ms : 0.0},
                   {"cpu_s", c.cpu_ms / 1000.0},
                   {"life_s", c.life_ms / 1000.0},
                   {"rss_mb", c.rss_kb / 1024.0},
                   {"peak_rss_mb", c.peak_kb / 1024.0}};
  }
  s["processes"] = procs;
  return s;
}

// --- the timeline -------------------------------------------------------------------------------

struct Line {
  double real_s;
  double sim_s;
  std::string source, text;
};

std::vector<Line> timeline(const Run& r) {
  std::vector<Line> out;
  for (const auto& e : r.entries) out.push_back({e.real_s, r.sim_of(e.real_s), e.source, e.text});
  // The world's own events: objects changing state, robots blocked and freed.
  for (const auto& [id, changes] : r.objects) {
    for (std::size_t k = 1; k < changes.size(); ++k) {
      const auto& [t, s] = changes[k];
      std::string what = s.state == "carried" && !s.carried_by.empty() ? "carried by " + s.carried_by : s.state;
      out.push_back({r.real_of(t), t, "world", fmt::format("{} {} at ({:.1f}, {:.1f})", id, what, s.x0, s.y0)});
    }
  }
  for (const auto& [id, v] : r.robots) {
    for (std::size_t k = 0; k < v.size(); ++k) {
      const bool was = k > 0 && v[k - 1].blocked;
      if (v[k].blocked != was) {
        out.push_back({r.real_of(v[k].sim_s), v[k].sim_s, "world",
                       fmt::format("{} {} at ({:.1f}, {:.1f})", id, v[k].blocked ? "blocked" : "free again", v[k].x, v[k].y)});
      }
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Line& a, const Line& b) { return a.real_s < b.real_s; });
  return out;
}

// --- the picture --------------------------------------------------------------------------------

struct Frame {
  double x0, y0, px_per_m;
  int w, h, margin;
  [[nodiscard]] cv::Point at(double x, double y) const {
    return {margin + static_cast<int>(std::lround((x - x0) * px_per_m)),
            h - margin - static_cast<int>(std::lround((y - y0) * px_per_m))};
  }
};

std::vector<cv::Point> poly(const Frame& f, const cadre::sim_world::Polygon& p) {
  std::vector<cv::Point> out;
  for (const auto& v : p) out.push_back(f.at(v.x(), v.y()));
  return out;
}

bool picture(const Run& r, const json& summary, const std::string& path) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const auto& v : r.world.area) {
    x0 = std::min(x0, v.x()), y0 = std::min(y0, v.y()), x1 = std::max(x1, v.x()), y1 = std::max(y1, v.y());
  }
  const double span = std::max(x1 - x0, y1 - y0);
  const double ppm = 800.0 / std::max(span, 1.0);
  const int margin = 40, legend = 330;
  const int map_w = static_cast<int>((x1 - x0) * ppm) + 2 * margin;
  const int map_h = static_cast<int>((y1 - y0) * ppm) + 2 * margin + 30;
  Frame f{x0, y0, ppm, map_w, map_h, margin};
  cv::Mat img(map_h, map_w + legend, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  // Patrol areas (the service's PatrolArea goals), pale.
  static const std::vector<cv::Scalar> pale{{250, 235, 220}, {220, 245, 250}, {230, 250, 225}, {245, 225, 245},
                                            {225, 240, 250}, {240, 240, 220}};
  int k = 0;
  for (const auto& g : r.goals) {
    if (g.value("class", std::string{}) != "PatrolArea" || !g["params"].contains("area")) continue;
    cadre::sim_world::Polygon p;
    for (const auto& v : g["params"]["area"]) p.emplace_back(v[0].get<double>(), v[1].get<double>());
    if (p.size() < 3) continue;
    auto pts = poly(f, p);
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, pale[static_cast<std::size_t>(k++) % pale.size()]);
    cv::polylines(img, pts, true, cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
  }
  // Grid every 5 m.
  for (double x = std::ceil(x0 / 5) * 5; x <= x1; x += 5) {
    cv::line(img, f.at(x, y0), f.at(x, y1), cv::Scalar(235, 235, 235), 1);
    cv::putText(img, fmt::format("{:g}", x), f.at(x, y0) + cv::Point(-8, 18), font, 0.4, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  }
  for (double y = std::ceil(y0 / 5) * 5; y <= y1; y += 5) {
    cv::line(img, f.at(x0, y), f.at(x1, y), cv::Scalar(235, 235, 235), 1);
    cv::putText(img, fmt::format("{:g}", y), f.at(x0, y) + cv::Point(-30, 5), font, 0.4, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  }
  cv::polylines(img, poly(f, r.world.area), true, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  auto safe = poly(f, r.world.safe_zone);
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{safe}, cv::Scalar(170, 230, 170));
  cv::putText(img, "safe zone", safe[0] + cv::Point(2, -4), font, 0.4, cv::Scalar(0, 110, 0), 1, cv::LINE_AA);
  for (const auto& o : r.world.obstacles) {
    auto pts = poly(f, o.polygon);
    if (o.on_map) {
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(110, 110, 110));
    } else {
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(180, 180, 255));
      cv::polylines(img, pts, true, cv::Scalar(0, 0, 200), 2, cv::LINE_AA);
    }
    cv::putText(img, o.on_map ? o.id : o.id + " (not on map)", pts[0] + cv::Point(0, 14), font, 0.4,
                o.on_map ? cv::Scalar(60, 60, 60) : cv::Scalar(0, 0, 180), 1, cv::LINE_AA);
  }
  // Robot tracks.
  static const std::vector<cv::Scalar> colours{{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214},
                                               {189, 103, 148}, {75, 86, 140}, {194, 119, 227}, {127, 127, 127},
                                               {34, 189, 188}, {207, 190, 23}, {0, 0, 0}};
  std::size_t ci = 0;
  std::map<std::string, cv::Scalar> colour_of;
  for (const auto& spec : r.world.robots) {
    const cv::Scalar c = colours[ci++ % colours.size()];
    colour_of[spec.id] = c;
    auto it = r.robots.find(spec.id);
    if (it == r.robots.end() || it->second.empty()) continue;
    std::vector<cv::Point> track;
    for (const auto& s : it->second) track.push_back(f.at(s.x, s.y));
    cv::polylines(img, track, false, c, 2, cv::LINE_AA);
    cv::circle(img, track.front(), 4, c, cv::FILLED, cv::LINE_AA);
    const auto& end = it->second.back();
    if (!end.client) {
      cv::drawMarker(img, track.back(), cv::Scalar(0, 0, 255), cv::MARKER_TILTED_CROSS, 14, 3);
    } else {
      cv::circle(img, track.back(), 6, c, 2, cv::LINE_AA);
    }
    cv::putText(img, spec.id, track.back() + cv::Point(7, -7), font, 0.4, c, 1, cv::LINE_AA);
  }
  // Objects: where they started (IED red square, inert blue circle), and where they ended.
  for (const auto& o : r.world.objects) {
    const bool ied = o.kind == ObjectKind::kIed;
    const cv::Scalar c = ied ? cv::Scalar(0, 0, 220) : cv::Scalar(220, 90, 0);
    const cv::Point p = f.at(o.position.x(), o.position.y());
    if (ied) {
      cv::rectangle(img, p - cv::Point(6, 6), p + cv::Point(6, 6), c, cv::FILLED);
    } else {
      cv::circle(img, p, 7, c, cv::FILLED, cv::LINE_AA);
    }
    cv::putText(img, o.id, p + cv::Point(9, 14), font, 0.45, c, 1, cv::LINE_AA);
    if (auto it = r.objects.find(o.id); it != r.objects.end() && !it->second.empty()) {
      const auto& last = it->second.back().second;
      if (std::hypot(last.x - o.position.x(), last.y - o.position.y()) > 0.3) {
        const cv::Point q = f.at(last.x, last.y);
        cv::rectangle(img, q - cv::Point(4, 4), q + cv::Point(4, 4), c, 2);
        if (last.state == "disposed") cv::putText(img, "disposed", q + cv::Point(6, 4), font, 0.35, c, 1, cv::LINE_AA);
      }
    }
  }
  // Where the team's identification goals were raised: a cross each.
  for (const auto& g : r.goals) {
    if (g.value("class", std::string{}) != "IdentifyObject") continue;
    if (auto p = point_param(g["params"], "position")) {
      cv::drawMarker(img, f.at(p->first, p->second), cv::Scalar(0, 0, 0), cv::MARKER_CROSS, 10, 1);
    }
  }
  cv::putText(img, fmt::format("{}: {} s simulated (time scale {:g})", r.world.name, std::lround(summary["sim_s"].get<double>()), r.scale),
              cv::Point(margin, map_h - 10), font, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // Legend and the summary on the right.
  int y = 40;
  const int lx = map_w + 10;
  auto text = [&](const std::string& s, cv::Scalar c = cv::Scalar(0, 0, 0), double size = 0.45) {
    cv::putText(img, s, cv::Point(lx, y), font, size, c, 1, cv::LINE_AA);
    y += 20;
  };
  text(fmt::format("IEDs disposed: {} / {}", summary["ieds"]["disposed"].get<int>(), summary["ieds"]["present"].get<int>()),
       cv::Scalar(0, 0, 0), 0.55);
  text(fmt::format("inert identified: {} / {}", summary["inert"]["identified"].get<int>(), summary["inert"]["present"].get<int>()));
  text(fmt::format("reports {} -> {} objects, {} merged", summary["reports"]["received"].get<int>(),
                   summary["reports"]["new_objects"].get<int>(), summary["reports"]["merged"].get<int>()));
  text(fmt::format("IdentifyObject goals: {}", summary["identify_goals"]["total"].get<int>()));
  text(fmt::format("goals lost: {}", summary["goals_lost"].get<int>()));
  text(fmt::format("longest blocked: {:.0f} s", summary["longest_blocked_sim_s"].get<double>()));
  y += 10;
  for (const auto& spec : r.world.robots) {
    cv::line(img, cv::Point(lx, y - 5), cv::Point(lx + 25, y - 5), colour_of[spec.id], 3);
    cv::putText(img, spec.id, cv::Point(lx + 32, y), font, 0.45, colour_of[spec.id], 1, cv::LINE_AA);
    y += 20;
  }
  y += 10;
  // Each legend entry: its symbol centred at (lx + 5, y - 5), then the text.
  const cv::Point sym{lx + 5, 0};
  auto at_line = [&] { return cv::Point(sym.x, y - 5); };
  cv::rectangle(img, at_line() - cv::Point(5, 5), at_line() + cv::Point(5, 5), cv::Scalar(0, 0, 220), cv::FILLED);
  text("      IED where it was; open square: where it ended");
  cv::circle(img, at_line(), 5, cv::Scalar(220, 90, 0), cv::FILLED, cv::LINE_AA);
  text("      inert look-alike");
  cv::drawMarker(img, at_line(), cv::Scalar(0, 0, 0), cv::MARKER_CROSS, 10, 1);
  text("      an IdentifyObject goal's position");
  cv::rectangle(img, at_line() - cv::Point(5, 5), at_line() + cv::Point(5, 5), cv::Scalar(110, 110, 110), cv::FILLED);
  text("      obstacle on the robots' map");
  cv::rectangle(img, at_line() - cv::Point(5, 5), at_line() + cv::Point(5, 5), cv::Scalar(0, 0, 200), 2);
  text("      obstacle not on the map");
  cv::drawMarker(img, at_line(), cv::Scalar(0, 0, 255), cv::MARKER_TILTED_CROSS, 10, 2);
  text("      a robot whose bridge was killed");
  cv::circle(img, at_line(), 4, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
  text("      a track's start (open circle: its end)");
  cv::rectangle(img, at_line() - cv::Point(5, 5), at_line() + cv::Point(5, 5), pale[0], cv::FILLED);
  text("      the patrol areas (PatrolArea goals)");
  return cv::imwrite(path, img);
}

// --- text ---------------------------------------------------------------------------------------

std::string summary_text(const json& s) {
  std::string out = fmt::format("===== mission report: {} (time scale {:g}; {:.0f} s simulated in {:.0f} s real) =====\n",
                                s["world"].get<std::string>(), s["time_scale"].get<double>(), s["sim_s"].get<double>(),
                                s["real_s"].get<double>());
  std::string each;
  for (const auto& i : s["ieds"]["each"]) {
    each += fmt::format("{}{} {}", each.empty() ? "" : ", ", i["id"].get<std::string>(),
                        i["disposed_sim_s"].is_null() ? std::string{"not disposed"}
                                                      : fmt::format("at {:.0f} s", i["disposed_sim_s"].get<double>()));
  }
  out += fmt::format("IEDs disposed / present:   {} / {} ({})\n", s["ieds"]["disposed"].get<int>(),
                     s["ieds"]["present"].get<int>(), each);
  if (!s["all_disposed"].is_null()) {
    out += fmt::format("all IEDs disposed:         {:.0f} s simulated after the operator's monitor ({:.0f} s real; "
                       "{:.0f} s real after the team started)\n",
                       s["all_disposed"]["sim_s_after_monitor"].get<double>(),
                       s["all_disposed"]["real_s_after_monitor"].get<double>(),
                       s["all_disposed"]["real_s_after_team_start"].get<double>());
  }
  out += fmt::format("inert objects identified:  {} / {}\n", s["inert"]["identified"].get<int>(), s["inert"]["present"].get<int>());
  out += fmt::format("object reports:            {} raised by the robots, {} received: {} new objects, {} duplicates merged, "
                     "{} by a carrier naming its object\n",
                     s["reports"]["raised"].get<int>(), s["reports"]["received"].get<int>(),
                     s["reports"]["new_objects"].get<int>(), s["reports"]["merged"].get<int>(),
                     s["reports"].value("named", 0));
  if (s["identify_goals"]["known"].get<bool>()) {
    std::string per;
    for (const auto& [id, n] : s["identify_goals"]["per_object"].items()) per += fmt::format("{}{} {}", per.empty() ? "" : ", ", id, n.get<int>());
    out += fmt::format("IdentifyObject goals:      {} ({}; {} at no object)\n", s["identify_goals"]["total"].get<int>(), per,
                       s["identify_goals"]["without_object"].get<int>());
  } else {
    out += "IdentifyObject goals:      unknown (no views.jsonl: the console could not read the service at the end)\n";
  }
  out += fmt::format("goals lost:                {}{}\n", s["goals_lost"].get<int>(),
                     s["goals_lost"].get<int>() > 0 ? " " + s["goals_lost_detail"].dump() : "");
  if (!s["reports_waiting_in_killed_outboxes"].empty()) {
    out += fmt::format("reports waiting in a killed bridge's outbox: {}\n", s["reports_waiting_in_killed_outboxes"].dump());
  }
  out += fmt::format("longest blocked:           {:.0f} s simulated\n", s["longest_blocked_sim_s"].get<double>());
  out += "faults and reorganizations (latency: real s, simulated s):\n";
  for (const auto& f : s["faults"]) {
    out += fmt::format("  {:6.1f} s  {}", f["real_s"].get<double>(), f["fault"].get<std::string>());
    if (!f.contains("reaction")) {
      out += "\n";
    } else if (f["reaction"].is_null()) {
      out += "  ->  no reaction seen\n";
    } else {
      out += fmt::format("  ->  {:.1f} s / {:.1f} s: {}\n", f["latency_real_s"].get<double>(), f["latency_sim_s"].get<double>(),
                         f["reaction"].get<std::string>());
    }
  }
  out += "where each robot's time went (simulated s; CPU over the process's life, resident memory at the end):\n";
  out += fmt::format("  {:<13} {:>7} {:>6} {:>8} {:>16} {:>8} {:>6} {:>7}  {}\n", "ROBOT", "DRIVING", "STILL", "BLOCKED",
                     "LONGEST BLOCKED", "NO LINK", "CPU", "RSS", "ROLES");
  for (const auto& [id, r] : s["robots"].items()) {
    std::string roles;
    for (const auto& [role, t] : r["roles_sim_s"].items()) roles += fmt::format("{}{} {:.0f}", roles.empty() ? "" : ", ", role, t.get<double>());
    out += fmt::format("  {:<13} {:>7.0f} {:>6.0f} {:>8.0f} {:>16.0f} {:>8.0f} {:>5} {:>7}  {}\n", id, r["driving_sim_s"].get<double>(),
                       r["still_sim_s"].get<double>(), r["blocked_sim_s"].get<double>(), r["longest_blocked_sim_s"].get<double>(),
                       r["no_base_client_sim_s"].get<double>(),
                       r.contains("cpu_percent") ? fmt::format("{:.0f}%", r["cpu_percent"].get<double>()) : "-",
                       r.contains("rss_mb") ? fmt::format("{:.0f} MB", r["rss_mb"].get<double>()) : "-",
                       roles.empty() ? "-" : roles);
  }
  for (const auto& [name, p] : s["processes"].items()) {
    if (s["robots"].contains(name)) continue;
    out += fmt::format("  {:<13} CPU {:.0f}% of a core over {:.0f} s, RSS {:.0f} MB\n", name, p["cpu_percent"].get<double>(),
                       p["life_s"].get<double>(), p["rss_mb"].get<double>());
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cadre-mission-report: the timeline, summary and picture of a cadre-sim team run (deploy/sim-team.sh)."};
  std::string world_file, dir, jsonl, png, summary_json;
  double scale = 1.0;
  bool show_timeline = false;
  app.add_option("--world", world_file, "the run's world file")->required();
  app.add_option("--run-dir", dir, "the run's folder (timeline.tsv, sim.out, views.jsonl, cost.tsv)")->required();
  app.add_option("--time-scale", scale, "the simulator's --time-scale")->capture_default_str()->check(CLI::Range(0.1, 10.0));
  app.add_flag("--timeline", show_timeline, "print the whole timeline before the summary");
  app.add_option("--jsonl", jsonl, "write the timeline as JSON Lines to FILE");
  app.add_option("--png", png, "write a picture of the run to FILE (PNG)");
  app.add_option("--summary-json", summary_json, "write the summary as one JSON document to FILE");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    fmt::print(stderr, "cadre-mission-report: {} (see --help)\n", e.what());
    return 2;
  }
  Run run;
  auto spec = cadre::sim_world::load_world_file(world_file);
  if (!spec) {
    fmt::print(stderr, "cadre-mission-report: {}\n", spec.error().message);
    return 2;
  }
  run.world = std::move(*spec);
  run.scale = scale;
  if (!load(run, dir)) return 2;
  const json summary = summarize(run);
  const auto lines = timeline(run);
  if (show_timeline) {
    for (const auto& l : lines) fmt::print("{:7.1f}s [{:7.1f}s sim]  [{}] {}\n", l.real_s, l.sim_s, l.source, l.text);
  }
  if (!jsonl.empty()) {
    std::ofstream f{jsonl};
    for (const auto& l : lines) {
      f << json{{"real_s", std::round(l.real_s * 1000) / 1000}, {"sim_s", std::round(l.sim_s * 1000) / 1000},
                {"source", l.source}, {"text", l.text}}.dump()
        << '\n';
    }
    if (!f) fmt::print(stderr, "cadre-mission-report: cannot write {}\n", jsonl);
  }
  std::fputs(summary_text(summary).c_str(), stdout);
  if (!summary_json.empty()) {
    std::ofstream f{summary_json};
    f << summary.dump(2) << '\n';
    if (!f) fmt::print(stderr, "cadre-mission-report: cannot write {}\n", summary_json);
  }
  if (!png.empty() && !picture(run, summary, png)) fmt::print(stderr, "cadre-mission-report: cannot write {}\n", png);
  std::fflush(stdout);
  return 0;
}
