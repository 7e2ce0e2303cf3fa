// cadre-reorgd: one replica of the team's Control Component on DDS (services/reorg/dds ReorgNode).
// Flags -> load the organization (and team) -> configure the node (journal recovery, DDS) ->
// READY=1 -> loop until SIGTERM/SIGINT (WATCHDOG=1 each iteration when systemd asks for it).
// Exit codes: 0 clean shutdown, 1 DDS or journal failure while running, 2 bad flags or config or
// a failed start (journal, DDS).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <systemd/sd-daemon.h>

#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/dds/reorg_node.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  std::string org_path, team_path, replica_id, journal;
  std::int32_t strength = 10;
  std::int64_t lease_ms = 500, grace_ms = 1000, sync_timeout_ms = 2000, takeover_ms = 0;
  std::uint32_t domain = 0;
  CLI::App app{"cadre-reorgd: one replica of the reorganization service (goal reasoning, organization model,\n"
               "reorganization, organizational reasoning) on Cyclone DDS. Its state lives in the journal."};
  app.add_option("--org", org_path, "organization file (YAML, config/README.md)")->required();
  app.add_option("--team", team_path, "team file: agents known before they announce themselves (YAML)");
  app.add_option("--replica-id", replica_id, "this replica's id (unique in the team)")->required();
  app.add_option("--strength", strength,
                 "election rank and epoch slot, 0..1023, distinct per replica (higher wins a tie)")
      ->capture_default_str()->check(CLI::Range(0, 1023));
  app.add_option("--lease-ms", lease_ms, "liveliness lease of this replica (asserted every lease/5)")
      ->capture_default_str()->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--journal", journal, "SQLite journal file; created when missing, recovered otherwise")
      ->required();
  app.add_option("--domain", domain, "DDS domain id (the Cyclone config comes from CYCLONEDDS_URI)")
      ->capture_default_str()->check(CLI::Range(0u, 232u));
  app.add_option("--grace-ms", grace_ms, "at start: take over as primary after this long without seeing one")
      ->capture_default_str()->check(CLI::Range(std::int64_t{0}, std::int64_t{3600000}));
  app.add_option("--takeover-ms", takeover_ms,
                 "take over this long after the live primary's liveliness was lost (its lease is the evidence)")
      ->capture_default_str()->check(CLI::Range(std::int64_t{0}, std::int64_t{3600000}));
  app.add_option("--sync-timeout-ms", sync_timeout_ms,
                 "primary: acks wait for every live backup to have the input, at most this long per backup")
      ->capture_default_str()->check(CLI::Range(std::int64_t{0}, std::int64_t{3600000}));
  app.footer("Exit codes: 0 stopped by SIGTERM/SIGINT, 1 DDS or journal failure while running,\n"
             "2 bad flags or config, or it could not start (journal unreadable, DDS participant failed).\n"
             "Example: CYCLONEDDS_URI=file://$PWD/config/cyclonedds/loopback.xml cadre-reorgd \\\n"
             "           --org config/organizations/ied.yaml --replica-id r1 --journal /var/lib/cadre/r1.db");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    fmt::print(stderr, "cadre-reorgd: {} (see --help)\n", e.what());
    return 2;
  }

  auto org = cadre::reorg::config::load_organization(org_path);
  if (!org) {
    fmt::print(stderr, "{}\n", org.error().message);
    return 2;
  }
  cadre::reorg::node::NodeConfig config{.org = *org};
  if (!team_path.empty()) {
    auto team = cadre::reorg::config::load_team(team_path, *org);
    if (!team) {
      fmt::print(stderr, "{}\n", team.error().message);
      return 2;
    }
    config.team = team->agents;
  }
  config.replica_id = replica_id;
  config.strength = strength;
  config.lease_ms = lease_ms;
  config.grace_ms = grace_ms;
  config.sync_timeout_ms = sync_timeout_ms;
  config.takeover_ms = takeover_ms;
  config.journal_path = journal;
  config.domain_id = domain;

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
