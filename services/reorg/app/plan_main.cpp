// cadre-plan: the Control Component offline. Organization + team (+ scenario) in; after each
// step, the goal tree and the assignment set out, as a table or as JSON Lines.
// Exit codes: 0 done, 1 a scenario step was rejected, 2 bad command line or input file.
#include <cstdio>

#include <CLI/CLI.hpp>

#include "cadre/reorg/plan/cli.hpp"

int main(int argc, char** argv) {
  cadre::reorg::plan::PlanOptions options;
  CLI::App app{"cadre-plan: run an organization and a scenario offline and print goals and assignments"};
  cadre::reorg::plan::add_flags(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return cadre::reorg::plan::run_plan(options, stdout, stderr);
}
