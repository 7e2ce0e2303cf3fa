// The operator console's command language: one line in, one typed Command out (no I/O, no DDS).
//
//   Result<Command> c = parse_command("monitor rect 0 0 100 50");
//   if (!c) print(c.error().message);   // "monitor: malformed polygon: ... expected 'x,y x,y x,y ...' or 'rect X0 Y0 X1 Y1'"
//   std::vector<std::string> lines = split_commands("monitor rect 0 0 9 9; assignments");
//
// Grammar (words separated by blanks; `help` lists it too):
//   monitor x,y x,y x,y ...        | monitor rect X0 Y0 X1 Y1      (>= 3 distinct points, finite)
//   identify OBJECT ied|inert
//   agents | goals | assignments | objects | events | map | status   (views)
//   possesses AGENT CAPABILITY VALUE  (VALUE in [0, 1])
//   decommission AGENT | readmit AGENT
//   pin GOAL AGENT | unpin GOAL | forbid ROLE AGENT | allow ROLE AGENT
//   achieved GOAL | failed GOAL | reorganize [full|partial]
//   wait CLASS [COUNT] | wait achieved CLASS [COUNT] | wait request [OBJECT] | wait objects COUNT
//   | wait event TEXT...   (scripts; each may end in `within MS`, else --wait-ms bounds it)
//   answer OBJECT|next ied|inert [within MS]   (scripts: wait for that request, then identify)
//   autoanswer ied|inert [near X,Y [RADIUS]] | autoanswer off   (scripts: answer requests as they come)
//   sleep MS
//   live on|off | help [COMMAND] | quit
// The parser checks syntax only; whether an object, agent or request exists is the model's
// (console.hpp `plan`). Errors are one line, kInvalidInput, and say what was expected.
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::console {

enum class View { kAgents, kGoals, kAssignments, kObjects, kEvents, kMap, kStatus };
[[nodiscard]] std::string_view to_string(View v);

struct MonitorCmd { reorg::Polygon area; };
struct IdentifyCmd { std::string object; bool ied = false; };
struct ShowCmd { View view = View::kStatus; };
struct PossessesCmd { std::string agent; std::string capability; double value = 0.0; };
struct DecommissionCmd { std::string agent; };
struct ReadmitCmd { std::string agent; };
struct PinCmd { std::uint64_t goal = 0; std::string agent; };
struct UnpinCmd { std::uint64_t goal = 0; };
struct ForbidCmd { std::string role; std::string agent; };
struct AllowCmd { std::string role; std::string agent; };
struct AchievedCmd { std::uint64_t goal = 0; };
struct FailedCmd { std::uint64_t goal = 0; };
struct ReorganizeCmd { bool full = true; };
// A Raft membership change of the reorganization service (its leader makes it, one at a time).
struct ReplicaCmd {
  enum class What { kAdd, kPromote, kRemove } what = What::kAdd;
  std::string replica;
};
// A script's wait (batch only): until the condition holds, at most within_ms (else --wait-ms).
struct WaitCmd {
  enum class What {
    kActive,    // COUNT goals of goal_class are Active
    kAchieved,  // COUNT goals of goal_class are Achieved
    kRequest,   // an identification request is pending for `text` (an object; "" any)
    kObjects,   // COUNT objects are known
    kEvent      // an event whose text contains `text` happens after the wait starts
  };
  std::string goal_class;
  std::size_t count = 1;
  What what = What::kActive;
  std::string text;
  std::optional<std::int64_t> within_ms;
};
// A script's answer to an identification request (batch only): waits for the request of
// `object` ("next": the first pending one) like `wait request`, then sends `identify`.
struct AnswerCmd {
  std::string object;  // "next": any
  bool ied = false;
  std::optional<std::int64_t> within_ms;
};
// A standing rule (batch only): while the script runs (waits, sleeps, acks), every pending
// request the first matching rule covers is answered with `ied` (`near`: objects within
// radius_m of the point; no point: every object). `off` drops every rule.
struct AutoAnswerCmd {
  bool off = false;
  bool ied = false;
  std::optional<reorg::Point> near;
  double radius_m = 1.0;
};
struct SleepCmd { std::int64_t ms = 0; };
struct LiveCmd { bool on = true; };
struct HelpCmd { std::string topic; };
struct QuitCmd {};
struct EmptyCmd {};  // a blank line or a comment (# ...)

using Command = std::variant<EmptyCmd, MonitorCmd, IdentifyCmd, ShowCmd, PossessesCmd, DecommissionCmd, ReadmitCmd,
                             PinCmd, UnpinCmd, ForbidCmd, AllowCmd, AchievedCmd, FailedCmd, ReorganizeCmd, ReplicaCmd, WaitCmd,
                             SleepCmd, LiveCmd, HelpCmd, QuitCmd, AnswerCmd, AutoAnswerCmd>;

[[nodiscard]] Result<Command> parse_command(std::string_view line);

// Splits `--exec` text at ';' (blank pieces dropped, each trimmed).
[[nodiscard]] std::vector<std::string> split_commands(std::string_view text);

// Command names (sorted), for completion.
[[nodiscard]] const std::vector<std::string>& command_names();
// The help text: every command, or one command's usage ("unknown command" error otherwise).
[[nodiscard]] Result<std::string> help_text(std::string_view topic);

// True when the command changes the organization (it is sent and acknowledged).
[[nodiscard]] bool is_sent(const Command& c);

}  // namespace cadre::console
