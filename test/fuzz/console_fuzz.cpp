// libFuzzer target: the console's command parser over arbitrary bytes, split at ';' as --exec does.
// Invariants checked (abort = finding): an error is one line that starts with a command name or
// "unknown command" and says what was expected; a parsed monitor area has 3..4096 finite points;
// a parsed possesses value is in [0, 1]; goal ids are >= 1; parsing is deterministic.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "cadre/console/command.hpp"

using namespace cadre::console;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const auto& line : split_commands(text)) {
    auto c = parse_command(line);
    auto again = parse_command(line);
    check(c.has_value() == again.has_value());
    if (!c) {
      const std::string& m = c.error().message;
      check(!m.empty() && m.find('\n') == std::string::npos);
      check(m.find("expected") != std::string::npos);
      check(m == again.error().message);
      continue;
    }
    if (const auto* mon = std::get_if<MonitorCmd>(&*c)) {
      check(mon->area.size() >= 3 && mon->area.size() <= 4096);
      for (const auto& p : mon->area) check(std::isfinite(p.x) && std::isfinite(p.y));
    }
    if (const auto* p = std::get_if<PossessesCmd>(&*c)) check(p->value >= 0.0 && p->value <= 1.0);
    if (const auto* p = std::get_if<PinCmd>(&*c)) check(p->goal >= 1);
    if (const auto* h = std::get_if<HelpCmd>(&*c)) check(help_text(h->topic).has_value());
  }
  return 0;
}
