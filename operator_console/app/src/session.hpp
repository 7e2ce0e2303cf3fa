// The console program's two modes over one Model + ConsoleNode:
//   run_batch: the commands of --exec / --script in order, plain text or JSON Lines on stdout,
//              stopping at the first failure; returns the exit code (kExit*).
//   run_interactive (interactive.cpp): readline prompt, live view, commands acknowledged in
//              the background.
// Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cadre/console/dds/console_node.hpp"

namespace cadre::console::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRejected = 1;   // the service rejected a command (its reason is printed)
inline constexpr int kExitBadInput = 2;   // bad flags, a bad command, an unknown object, no pending request, ...
inline constexpr int kExitNoPrimary = 3;  // no primary reachable, or no ack / wait condition within --wait-ms
inline constexpr int kExitDds = 4;        // DDS failure

struct Options {
  dds::NodeConfig node;
  Vocabulary vocabulary;  // the --org file's console: section (empty: none)
  std::string org_path;
  bool json = false;
  std::int64_t wait_ms = 10000;
  int map_width = 0;  // 0: from the terminal (interactive) or 60
  int map_height = 14;
};

[[nodiscard]] std::int64_t now_ms();
// `script`: the --script file the lines come from (1-based line numbers in errors), or "" for --exec.
[[nodiscard]] int run_batch(const Options& options, const std::vector<std::string>& lines,
                            const std::string& script = {});
[[nodiscard]] int run_interactive(const Options& options);

}  // namespace cadre::console::app
