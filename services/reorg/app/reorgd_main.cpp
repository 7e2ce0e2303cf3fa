// cadre-reorgd: one replica of the team's Control Component on DDS (services/reorg/dds ReorgNode):
// the replicas form a Raft cluster (libraft) whose leader orders the inputs and publishes.
// Flags -> load the organization (and team) -> configure the node (journal, DDS, Raft) ->
// READY=1 -> loop until SIGTERM/SIGINT (WATCHDOG=1 each iteration when systemd asks for it).
// Exit codes: 0 clean shutdown, 1 DDS, journal or Raft failure while running (systemd restarts
// it on its journal), 2 bad flags or config or a failed start (journal, DDS).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <systemd/sd-daemon.h>

#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/dds/reorg_node.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in{list};
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  std::string org_path, team_path, replica_id, journal, replicas = "r1,r2,r3";
  std::int64_t lease_ms = 500;
  unsigned election_ms = 300, heartbeat_ms = 50, raft_tick_ms = 10;
  std::uint32_t domain = 0;
  std::size_t final_goals = 4096;
  std::uint64_t archived_goals = 100'000;
  std::int64_t final_age_s = 600, sender_expiry_s = 3600;
  CLI::App app{"cadre-reorgd: one replica of the reorganization service (goal reasoning, organization model,\n"
               "reorganization, organizational reasoning) on Cyclone DDS. The replicas agree through Raft\n"
               "(libraft): an input is acknowledged only once a majority has it on disk. Its state lives in\n"
               "the journal."};
  app.add_option("--org", org_path, "organization file (YAML, config/README.md)")->required();
  app.add_option("--team", team_path,
                 "team file: agents known before they announce themselves (YAML; the same on every replica)");
  app.add_option("--replica-id", replica_id, "this replica's name (one of --replicas)")->required();
  app.add_option("--replicas", replicas,
                 "the Raft cluster for a new journal, comma-separated names (a journal that has one keeps its own;\n"
                 "3 tolerates one failure, 2 none)")
      ->capture_default_str();
  bool join = false;
  bool no_standby = false;
  app.add_flag("--join", join,
               "a new replica joining a running cluster: its new journal gets no configuration; it waits until\n"
               "an operator adds it (cadre-console: replica add NAME, then replica promote NAME)");
  app.add_option("--journal", journal, "SQLite journal file (Raft's term, vote, log and snapshot); created when missing")
      ->required();
  app.add_option("--domain", domain, "DDS domain id (the Cyclone config comes from CYCLONEDDS_URI)")
      ->capture_default_str()->check(CLI::Range(0u, 232u));
  app.add_option("--lease-ms", lease_ms, "liveliness lease of this replica and of the agents (asserted every lease/5)")
      ->capture_default_str()->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--election-timeout-ms", election_ms,
                 "Raft election timeout T: a follower that hears no leader for a random time in [T, 2T] elects")
      ->capture_default_str()->check(CLI::Range(20u, 60000u));
  app.add_option("--heartbeat-ms", heartbeat_ms, "Raft heartbeat period of the leader (at most T/2)")
      ->capture_default_str()->check(CLI::Range(5u, 30000u));
  app.add_option("--raft-tick-ms", raft_tick_ms,
                 "how often libraft's timers are checked (0: once per heartbeat); a follower elects at most this late")
      ->capture_default_str()->check(CLI::Range(0u, 1000u));
  app.add_option("--keep-final-goals", final_goals,
                 "final goal instances (achieved, failed, ...) kept in the live state; older ones go to the archive")
      ->capture_default_str();
  app.add_option("--keep-final-s", final_age_s, "and for at most this many seconds")
      ->capture_default_str()->check(CLI::Range(std::int64_t{1}, std::int64_t{31536000}));
  app.add_option("--archive-goals", archived_goals,
                 "the journal's goal archive keeps about this many of the newest archived goals (some 200 bytes\n"
                 "each); older ones are deleted. 0 keeps every one (the journal then grows without bound)")
      ->capture_default_str();
  app.add_flag("--no-standby-writers", no_standby,
               "a follower opens no idle writers for the next term (a new leader then creates its writers\n"
               "after its election, and agents get its first assignments one discovery round later)");
  app.add_option("--sender-expiry-s", sender_expiry_s,
                 "a sender unseen this long is forgotten (it must then start a new incarnation)")
      ->capture_default_str()->check(CLI::Range(std::int64_t{1}, std::int64_t{31536000}));
  app.footer("Environment: CYCLONEDDS_URI (the Cyclone config); CADRE_UNSAFE_ACK_BEFORE_COMMIT=1 acknowledges\n"
             "inputs before commit, for fault-injection tests only (acknowledged inputs can then be lost).\n"
             "Exit codes: 0 stopped by SIGTERM/SIGINT, 1 DDS, journal or Raft failure while running,\n"
             "2 bad flags or config, or it could not start (journal unreadable, DDS participant failed).\n"
             "Example (three replicas, one per robot or laptop):\n"
             "  CYCLONEDDS_URI=file://$PWD/config/cyclonedds/loopback.xml cadre-reorgd \\\n"
             "     --org config/organizations/ied.yaml --replica-id r1 --replicas r1,r2,r3 --journal /var/lib/cadre/r1.db");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    fmt::print(stderr, "cadre-reorgd: {} (see --help)\n", e.what());
    return 2;
  }
  if (2 * heartbeat_ms > election_ms) {
    fmt::print(stderr, "cadre-reorgd: --heartbeat-ms {} must be at most half of --election-timeout-ms {}\n",
               heartbeat_ms, election_ms);
    return 2;
  }

  std::vector<cadre::reorg::Diagnostic> warnings;
  auto org = cadre::reorg::config::load_organization(org_path, &warnings);
  if (!org) {
    fmt::print(stderr, "{}\n", org.error().message);
    return 2;
  }
  cadre::reorg::node::NodeConfig config{.org = *org};
  if (!team_path.empty()) {
    auto team = cadre::reorg::config::load_team(team_path, *org, &warnings);
    if (!team) {
      fmt::print(stderr, "{}\n", team.error().message);
      return 2;
    }
    config.team = team->agents;
  }
  for (const auto& w : warnings) {
    fmt::print(stderr, "cadre-reorgd: warning: {}:{}:{}: {}\n", w.where.file, w.where.line, w.where.column, w.message);
  }
  config.replica_id = replica_id;
  config.replicas = split(replicas);
  config.join = join;
  config.lease_ms = lease_ms;
  config.election_timeout_ms = election_ms;
  config.heartbeat_ms = heartbeat_ms;
  config.raft_tick_ms = raft_tick_ms;
  config.journal_path = journal;
  config.domain_id = domain;
  config.retention.final_goals = final_goals;
  config.retention.final_age_ms = final_age_s * 1000;
  config.retention.sender_expiry_ms = sender_expiry_s * 1000;
  config.archived_goals = archived_goals;
  config.standby_writers = !no_standby;
  if (const char* unsafe = std::getenv("CADRE_UNSAFE_ACK_BEFORE_COMMIT"); unsafe != nullptr && std::string{unsafe} == "1") {
    config.unsafe_ack_before_commit = true;
    fmt::print(stderr, "cadre-reorgd: WARNING: CADRE_UNSAFE_ACK_BEFORE_COMMIT=1: inputs are acknowledged before "
                       "they are committed; acknowledged inputs can be lost (fault injection only)\n");
  }

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  cadre::reorg::node::ReorgNode node;
  if (auto ok = node.configure(std::move(config)); !ok) {
    fmt::print(stderr, "cadre-reorgd: {}\n", ok.error().message);
    return 2;
  }
  (void)sd_notify(0, "READY=1");
  const bool watchdog = std::getenv("WATCHDOG_USEC") != nullptr;
  auto ok = node.run(g_stop, [watchdog] {
    if (watchdog) (void)sd_notify(0, "WATCHDOG=1");
  });
  (void)sd_notify(0, "STOPPING=1");
  node.shutdown();
  if (!ok) {
    fmt::print(stderr, "cadre-reorgd: {}\n", ok.error().message);
    return 1;
  }
  return 0;
}
