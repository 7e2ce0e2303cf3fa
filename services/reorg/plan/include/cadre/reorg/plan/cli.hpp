// cadre-plan's command line and top level, as a library so tests run it in-process.
//
//   PlanOptions o{.org = "config/organizations/ied.yaml", .team = "config/teams/lab.yaml"};
//   int rc = run_plan(o, stdout, stderr);   // 0 ok, 1 step rejected, 2 bad input
#pragma once

#include <cstdio>
#include <string>

namespace CLI {
class App;
}

namespace cadre::reorg::plan {

struct PlanOptions {
  std::string org;
  std::string team;
  std::string scenario;
  bool json = false;
  bool keep_going = false;
  bool quiet_warnings = false;
};

void add_flags(CLI::App& app, PlanOptions& options);
[[nodiscard]] int run_plan(const PlanOptions& options, std::FILE* out, std::FILE* err);

}  // namespace cadre::reorg::plan
