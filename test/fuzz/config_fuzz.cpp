// libFuzzer target: any bytes through parse_organization, parse_team and parse_scenario.
//
// The parsers must return (never throw, crash, hang or blow up memory) and keep their promises:
// an accepted organization passes validate() and every element has a location; an accepted team
// has only known types and possesses values in [0, 1]; a rejection is a non-empty message whose
// lines all start with the file name. The same bytes go to all three parsers, so a seed of any
// kind (test/fuzz/corpus/config/) helps every one of them.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/reorg/config/loader.hpp"

namespace {

using cadre::reorg::Diagnostic;
using cadre::reorg::Organization;
using cadre::reorg::SourceLocation;
using cadre::reorg::config::Team;

const std::string kFile = "fuzz.yaml";

struct Fixtures {
  Organization ied;
  Organization wildfire;
  Team lab;
  Team wildfire_team;
};

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "config_fuzz: %s\n", what.c_str());
  std::abort();
}

void check(bool ok, const char* what) {
  if (!ok) die(what);
}

Fixtures load_fixtures() {
  const std::string root = CADRE_SOURCE_DIR;
  Fixtures f;
  auto ied = cadre::reorg::config::load_organization(root + "/config/organizations/ied.yaml");
  auto wildfire = cadre::reorg::config::load_organization(root + "/config/organizations/wildfire.yaml");
  if (!ied || !wildfire) die("cannot load the shipped organizations");
  f.ied = *ied;
  f.wildfire = *wildfire;
  auto lab = cadre::reorg::config::load_team(root + "/config/teams/lab.yaml", f.ied);
  auto team = cadre::reorg::config::load_team(root + "/config/teams/wildfire.yaml", f.wildfire);
  if (!lab || !team) die("cannot load the shipped teams");
  f.lab = *lab;
  f.wildfire_team = *team;
  return f;
}

const Fixtures& fixtures() {
  static const Fixtures f = load_fixtures();
  return f;
}

bool located(const SourceLocation& w) {
  return w.file == kFile && w.line > 0 && w.column > 0;
}

void check_message(const cadre::Error& e) {
  check(!e.message.empty(), "empty error message");
  std::size_t start = 0;
  while (start <= e.message.size()) {
    const std::size_t end = std::min(e.message.find('\n', start), e.message.size());
    check(std::string_view(e.message).substr(start, end - start).starts_with(kFile),
          "error line without file name");
    start = end + 1;
  }
}

void check_organization(const Organization& org) {
  check(!cadre::reorg::has_errors(cadre::reorg::validate(org)), "accepted organization fails validate()");
  for (const auto& g : org.goals.goals) {
    check(located(g.where), "goal class without location");
    for (const auto& p : g.params) check(located(p.where), "parameter without location");
  }
  for (const auto& e : org.goals.events) check(located(e.where), "event class without location");
  for (const auto& t : org.goals.triggers) check(located(t.where), "trigger without location");
  for (const auto& p : org.goals.precedences) check(located(p.where), "precedence without location");
  for (const auto& r : org.roles) check(located(r.where), "role without location");
  for (const auto& c : org.capabilities) check(located(c.where), "capability without location");
  for (const auto& t : org.agent_types) check(located(t.where), "agent type without location");
  for (const auto& b : org.policies.behavioural) check(located(b.where), "policy without location");
}

void check_team(const Team& team, const Organization& org) {
  for (const auto& a : team.agents) {
    check(located(a.where), "agent without location");
    check(!a.types.empty(), "agent without types");
    for (const auto& t : a.types) check(org.find_type(t) != nullptr, "agent of an unknown type");
    for (const auto& [cap, v] : a.possesses) {
      check(org.find_capability(cap) != nullptr, "unknown capability possessed");
      check(std::isfinite(v) && v >= 0.0 && v <= 1.0, "possesses outside [0, 1]");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  (void)fixtures();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace config = cadre::reorg::config;
  const Fixtures& f = fixtures();
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  std::vector<Diagnostic> warnings;
  if (auto org = config::parse_organization(text, kFile, &warnings)) {
    check_organization(*org);
  } else {
    check_message(org.error());
  }
  for (const auto* org : {&f.ied, &f.wildfire}) {
    if (auto team = config::parse_team(text, kFile, *org, &warnings)) {
      check_team(*team, *org);
    } else {
      check_message(team.error());
    }
  }
  for (const auto& [org, team] : {std::pair{&f.ied, &f.lab}, std::pair{&f.wildfire, &f.wildfire_team}}) {
    if (auto s = config::parse_scenario(text, kFile, *org, team)) {
      for (const auto& step : s->steps) check(located(step.where), "step without location");
    } else {
      check_message(s.error());
    }
  }
  return 0;
}
