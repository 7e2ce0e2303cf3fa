// cadre-console: the operator's terminal (operator_console/README.md). Parses flags, then runs
// interactively (readline, live view) or the commands of --exec / --script.
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cadre/console/command.hpp"
#include "cadre/console/identity.hpp"
#include "cadre/console/model.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "session.hpp"

#ifndef CADRE_DEFAULT_ORG
#define CADRE_DEFAULT_ORG "config/organizations/ied.yaml"
#endif

namespace {

// "X,Y" or "X,Y,THETA" (finite numbers; metres, radians).
std::optional<cadre::console::Pose> parse_pose(const std::string& text) {
  std::vector<double> v;
  std::string_view rest{text};
  while (true) {
    const auto comma = rest.find(',');
    std::string_view part = rest.substr(0, comma);
    if (!part.empty() && part.front() == '+') part.remove_prefix(1);
    double x = 0;
    auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), x);
    if (part.empty() || ec != std::errc{} || p != part.data() + part.size() || !std::isfinite(x)) return std::nullopt;
    v.push_back(x);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (v.size() != 2 && v.size() != 3) return std::nullopt;
  return cadre::console::Pose{v[0], v[1], v.size() == 3 ? v[2] : 0.0};
}

}  // namespace

int main(int argc, char** argv) {
  using namespace cadre::console::app;
  Options o;
  std::string id = "laptop";
  std::string console_id;
  std::string exec;
  std::string script;
  bool agent = false;
  bool no_agent = false;
  bool no_divide = false;
  std::string org_path = CADRE_DEFAULT_ORG;
  std::string pose;
  CLI::App app{"cadre-console: the operator's terminal. Tasks the team (monitor), answers identification\n"
               "requests (identify), manipulates the organization (possesses, decommission, readmit, pin,\n"
               "forbid, ...) and shows agents, goals, assignments, objects, events and a map.\n"
               "Interactive without --exec/--script ('help' lists the commands).\n"
               "The organization's names it acts on (the goal monitor is raised on, the goals that name\n"
               "objects, the identification request and its answer, the map's areas, the agent type it\n"
               "announces) come from the --org file's console: section (config/README.md); without one,\n"
               "monitor and identify are unavailable (they say so) and 'status' lists what is missing.\n\n"
               "Exit codes: 0 every command done; 1 a command was rejected by the service (reason printed);\n"
               "2 bad flags or a bad command (syntax, unknown object/agent/goal, no pending request): nothing\n"
               "sent; 3 no primary reachable, or no ack / wait condition within --wait-ms; 4 DDS failure.\n\n"
               "Script commands (--exec/--script only; a bad line is reported as FILE:LINE and nothing is sent):\n"
               "  wait CLASS [COUNT]           until COUNT (1) goals of CLASS are Active\n"
               "  wait achieved CLASS [COUNT]  until COUNT goals of CLASS are achieved\n"
               "  wait request [OBJECT]        until an identification request (for OBJECT) is pending\n"
               "  wait objects COUNT           until COUNT objects are known\n"
               "  wait event TEXT...           until an event containing TEXT happens (see 'events')\n"
               "      each wait (and answer) may end in 'within MS'; else --wait-ms bounds it (exit 3)\n"
               "  answer OBJECT|next ied|inert [within MS]  wait for that request (next: any), then answer it\n"
               "  autoanswer ied|inert [near X,Y [RADIUS]]  answer requests as they come (near: objects within\n"
               "      RADIUS m, default 1, of X,Y; rules in order, the first match answers); autoanswer off\n"
               "  sleep MS                     follow the team for MS"};
  app.add_option("--org", org_path, "the organization file (YAML, config/README.md), the service's")
      ->capture_default_str()->check(CLI::ExistingFile);
  app.add_option("--id", id, "the console's agent id")->capture_default_str();
  app.add_option("--pose", pose,
                 "where the console's agent is, X,Y[,THETA] (metres, radians): the map shows it there;\n"
                 "without it the map leaves it out (it announces 0,0)");
  app.add_option("--console-id", console_id,
                 "the sender id of its commands, stable across runs (each run is a new incarnation); one\n"
                 "running console each. Default: console/<user>@<host>, or .../2, .../3 while that one runs");
  app.add_option("--domain", o.node.domain_id, "DDS domain id (the Cyclone config comes from CYCLONEDDS_URI)")
      ->capture_default_str()->check(CLI::Range(0u, 232u));
  app.add_option("--exec", exec, "run these commands (separated by ';') and exit");
  app.add_option("--script", script, "run the commands of FILE (one per line, # comments) and exit")
      ->check(CLI::ExistingFile);
  app.add_flag("--json", o.json, "with --exec/--script: JSON Lines (one document per view or result)");
  app.add_option("--wait-ms", o.wait_ms, "bound on waiting for a primary, an ack or a 'wait' condition")
      ->capture_default_str()->check(CLI::Range(std::int64_t{1}, std::int64_t{3600000}));
  app.add_flag("--agent", agent,
               "announce the console's agent (of the console section's agent_type) also with --exec/--script");
  app.add_flag("--no-agent", no_agent, "announce no agent (an observer console), also interactively");
  app.add_flag("--no-divide", no_divide,
               "the console's agent does not divide areas (announces console.divide's capability as 0;\n"
               "another agent must divide)");
  app.add_option("--subareas", o.node.divide_parts, "strips per divided area (0: one per live patrolling agent)")
      ->capture_default_str()->check(CLI::Range(std::size_t{0}, std::size_t{26}));
  app.add_option("--lease-ms", o.node.lease_ms, "liveliness lease of the console's agent")
      ->capture_default_str()->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--resend-ms", o.node.resend_ms, "resend an unacknowledged command after this long")
      ->capture_default_str()->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--map-width", o.map_width, "map width in characters (0: the terminal's)")
      ->check(CLI::Range(0, 400));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    fmt::print(stderr, "cadre-console: {} (see --help)\n", e.what());
    return kExitBadInput;
  }
  if (!exec.empty() && !script.empty()) {
    fmt::print(stderr, "cadre-console: --exec and --script exclude each other (see --help)\n");
    return kExitBadInput;
  }
  const bool batch = !exec.empty() || !script.empty();
  auto org = cadre::reorg::config::load_organization_file(org_path);
  if (!org) {
    fmt::print(stderr, "cadre-console: {} (--org)\n", org.error().message);
    return kExitBadInput;
  }
  o.org_path = org_path;
  o.vocabulary = org->console.value_or(cadre::console::Vocabulary{});
  o.node.agent_id = (no_agent || (batch && !agent)) ? "" : id;
  if (!o.node.agent_id.empty() && o.vocabulary.agent_type.value().empty()) {
    fmt::print(stderr, "cadre-console: {} has no console.agent_type: the console announces no agent\n", org_path);
    o.node.agent_id.clear();
  }
  if (!o.node.agent_id.empty()) {
    o.node.agent_types = {o.vocabulary.agent_type.value()};
    for (const auto& [c, v] : org->organization.type_possesses({o.vocabulary.agent_type})) o.node.possesses[c.value()] = v;
  }
  if (!pose.empty()) {
    auto at = parse_pose(pose);
    if (!at) {
      fmt::print(stderr, "cadre-console: --pose '{}' is not X,Y or X,Y,THETA (finite numbers)\n", pose);
      return kExitBadInput;
    }
    o.node.pose = *at;
  }
  o.node.divide = !no_divide;
  // Held (an flock) until the process ends: no other console on this host sends under this id.
  const bool exact = !console_id.empty();
  auto sender = cadre::console::ConsoleId::acquire(
      cadre::console::console_lock_dir(),
      exact ? console_id : cadre::console::default_console_id(cadre::console::current_user(),
                                                              cadre::console::current_host()),
      exact);
  if (!sender) {
    fmt::print(stderr, "cadre-console: {}\n", sender.error().message);
    return kExitBadInput;
  }
  o.node.console_id = sender->id();  // the incarnation: the UTC ms now (ConsoleNode::create)
  if (!batch) return run_interactive(o);
  std::vector<std::string> lines;
  if (!exec.empty()) {
    lines = cadre::console::split_commands(exec);
  } else {
    std::ifstream f{script};
    std::string l;
    while (std::getline(f, l)) lines.push_back(l);
  }
  return run_batch(o, lines, script);
}
