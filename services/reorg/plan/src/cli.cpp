#include "cadre/reorg/plan/cli.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cadre/reorg/plan/runner.hpp"

namespace cadre::reorg::plan {

void add_flags(CLI::App& app, PlanOptions& o) {
  app.add_option("--org", o.org, "organization file (YAML, config/README.md)")->required();
  app.add_option("--team", o.team, "team file: the agents (YAML)")->required();
  app.add_option("--scenario", o.scenario, "scenario file: the steps to run after the initial trigger (YAML)");
  app.add_flag("--json", o.json, "print one JSON object per step (JSON Lines) instead of tables");
  app.add_flag("--keep-going", o.keep_going, "report a rejected step and go on with the next one");
  app.add_flag("--no-warnings", o.quiet_warnings, "do not print the organization's and the team's warnings");
  app.footer(
      "Exit codes: 0 all steps applied, 1 a scenario step was rejected, 2 bad command line or input file.\n"
      "Example: cadre-plan --org config/organizations/ied.yaml --team config/teams/lab.yaml \\\n"
      "                    --scenario config/scenarios/lab-run.yaml");
}

int run_plan(const PlanOptions& o, std::FILE* out, std::FILE* err) {
  std::vector<Diagnostic> warnings;
  auto org = config::load_organization(o.org, &warnings);
  if (!org) {
    fmt::print(err, "{}\n", org.error().message);
    return 2;
  }
  if (!o.quiet_warnings) {
    for (const auto& w : warnings) fmt::print(err, "{}\n", to_string(w));
  }
  warnings.clear();
  auto team = config::load_team(o.team, *org, &warnings);
  if (!team) {
    fmt::print(err, "{}\n", team.error().message);
    return 2;
  }
  if (!o.quiet_warnings) {
    for (const auto& w : warnings) fmt::print(err, "{}\n", to_string(w));
  }
  std::optional<config::Scenario> scenario;
  if (!o.scenario.empty()) {
    auto s = config::load_scenario(o.scenario, *org, &*team);
    if (!s) {
      fmt::print(err, "{}\n", s.error().message);
      return 2;
    }
    scenario = std::move(*s);
  }
  ScenarioRunner runner{*org, *team};
  auto emit = [&](const StepRecord& r) {
    if (o.json) {
      fmt::print(out, "{}\n", render_json(r).dump());
    } else {
      fmt::print(out, "{}\n", render_text(r));
    }
    std::fflush(out);
  };
  auto first = runner.start();
  if (!first) {
    fmt::print(err, "{}\n", first.error().message);
    return 2;  // the team does not fit the organization
  }
  emit(*first);
  int rc = 0;
  if (scenario) {
    for (const auto& step : scenario->steps) {
      auto r = runner.step(step);
      if (!r) {
        fmt::print(err, "{}\n", r.error().message);
        rc = 1;
        if (!o.keep_going) break;
        continue;
      }
      emit(*r);
    }
  }
  return rc;
}

}  // namespace cadre::reorg::plan
