// Interactive mode: GNU readline in callback mode (so the DDS side is polled while the operator
// types), history, completion of commands / agents / objects / goals, and a live view redrawn
// on change (at most every 250 ms) above the prompt. Without a terminal on stdin it reads
// plain lines and prints results and events as lines (no screen control).
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <readline/history.h>
#include <readline/readline.h>

#include <fmt/format.h>

#include "cadre/console/command.hpp"
#include "cadre/console/views.hpp"
#include "session.hpp"

namespace cadre::console::app {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }

class Interactive;
Interactive* g_self = nullptr;  // readline's callbacks are plain functions

class Interactive {
 public:
  Interactive(const Options& o, Model& m, dds::ConsoleNode& n, bool tty)
      : options_(o), model_(m), node_(n), tty_(tty) {}

  int run() {
    g_self = this;
    prompt_ = fmt::format("{}> ", options_.node.agent_id.empty() ? "console" : options_.node.agent_id);
    if (tty_) {
      rl_attempted_completion_function = &Interactive::complete;
      rl_callback_handler_install(prompt_.c_str(), &Interactive::on_line);
      live_ = true;
    }
    std::string hello = fmt::format(
        "cadre-console {} (incarnation {}): 'help' lists the commands; 'live off' stops the live view.",
        node_.console_id(), node_.incarnation());
    for (const auto& u : unavailable(model_.vocabulary())) {
      hello += fmt::format("\nunavailable with {}: {}", model_.source(), u);
    }
    say(hello);
    std::string plain;  // non-tty input buffer
    std::uint64_t drawn = ~0ull;
    std::int64_t last_draw = 0;
    std::size_t events_printed = model_.events().empty() ? 0 : model_.events().back().n;
    while (!g_stop.load() && !quit_) {
      pollfd fd{STDIN_FILENO, POLLIN, 0};
      const int ready = ::poll(&fd, stdin_open_ ? 1 : 0, 50);
      if (ready > 0 && (fd.revents & (POLLIN | POLLHUP)) != 0) {
        if (tty_) {
          rl_callback_read_char();
        } else {
          char buf[4096];
          const ssize_t got = ::read(STDIN_FILENO, buf, sizeof buf);
          if (got <= 0) {
            stdin_open_ = false;
            quit_ = true;
          } else {
            plain.append(buf, static_cast<std::size_t>(got));
            for (auto nl = plain.find('\n'); nl != std::string::npos; nl = plain.find('\n')) {
              const std::string line = plain.substr(0, nl);
              plain.erase(0, nl + 1);
              handle(line);
            }
          }
        }
      }
      if (auto ok = node_.poll(now_ms()); !ok) {
        say("DDS failure: " + ok.error().message);
        exit_code_ = kExitDds;
        break;
      }
      for (const auto& o : node_.take_outcomes()) {
        say(o.rejected ? fmt::format("rejected #{} '{}': {}", o.seq, o.note, o.reason)
                       : fmt::format("applied #{} '{}'", o.seq, o.note));
      }
      if (live_) {
        if (model_.version() != drawn && now_ms() - last_draw >= 250) {
          redraw();
          drawn = model_.version();
          last_draw = now_ms();
        }
      } else {
        // Not live: new events as lines.
        for (const auto& e : model_.events()) {
          if (e.n <= events_printed) continue;
          say(fmt::format("[{:.1f}s] {}", static_cast<double>(e.at_ms) / 1000.0, e.text));
        }
      }
      if (!model_.events().empty()) events_printed = model_.events().back().n;
    }
    if (tty_) {
      rl_callback_handler_remove();
      std::fputs("\n", stdout);
    }
    g_self = nullptr;
    return exit_code_;
  }

 private:
  ViewOptions view_options() const {
    ViewOptions v;
    int cols = 80;
    if (winsize ws{}; ::ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) cols = ws.ws_col;
    v.map_width = options_.map_width > 0 ? options_.map_width : std::min(cols - 2, 100);
    v.map_height = options_.map_height;
    v.in_flight = node_.in_flight();
    v.console_id = node_.console_id();
    v.events = 0;
    return v;
  }

  // Prints above the prompt, keeping what the operator is typing.
  template <typename Fn>
  void around_prompt(Fn&& print) {
    if (!tty_) {
      print();
      std::fflush(stdout);
      return;
    }
    char* saved = rl_copy_text(0, rl_end);
    const int point = rl_point;
    rl_set_prompt("");
    rl_replace_line("", 0);
    rl_redisplay();
    print();
    rl_set_prompt(prompt_.c_str());
    rl_replace_line(saved, 0);
    rl_point = point;
    rl_redisplay();
    std::free(saved);
  }

  void say(const std::string& text) {
    std::string t = text;
    if (t.empty() || t.back() != '\n') t += '\n';
    if (live_) {
      last_output_ = t;
      redraw();
      return;
    }
    around_prompt([&] { std::fputs(t.c_str(), stdout); });
  }

  void redraw() {
    around_prompt([&] {
      std::string screen = "\033[H\033[2J";
      screen += render_dashboard(model_, view_options());
      const auto flight = node_.in_flight();
      for (const auto& f : flight) screen += "in flight: " + f + "\n";
      if (!last_output_.empty()) screen += "\n" + last_output_;
      std::fputs(screen.c_str(), stdout);
      std::fflush(stdout);
    });
  }

  void handle(const std::string& line) {
    auto parsed = parse_command(line);
    if (!parsed) {
      say("error: " + parsed.error().message);
      return;
    }
    const Command& c = *parsed;
    if (std::holds_alternative<EmptyCmd>(c)) return;
    if (std::holds_alternative<QuitCmd>(c)) {
      quit_ = true;
      return;
    }
    if (const auto* l = std::get_if<LiveCmd>(&c)) {
      live_ = l->on && tty_;
      say(live_ ? "live view on" : "live view off: events are printed as lines");
      return;
    }
    if (const auto* h = std::get_if<HelpCmd>(&c)) {
      say(*help_text(h->topic));
      return;
    }
    if (const auto* s = std::get_if<ShowCmd>(&c)) {
      say(render_text(s->view, model_, view_options()));
      return;
    }
    if (std::holds_alternative<WaitCmd>(c) || std::holds_alternative<SleepCmd>(c) ||
        std::holds_alternative<AutoAnswerCmd>(c)) {
      say("error: wait, sleep and autoanswer are for --exec and --script; here the live view follows the team");
      return;
    }
    if (const auto* a = std::get_if<AnswerCmd>(&c)) {
      say(fmt::format("error: answer is for --exec and --script; here: identify {} {}", a->object,
                      a->ied ? "ied" : "inert"));
      return;
    }
    if (!model_.primary()) {
      say(fmt::format("no primary reachable: '{}' not sent (nothing is queued; try again when 'status' shows a "
                      "primary)",
                      line));
      return;
    }
    auto out = plan(model_, c, line);
    if (!out) {
      say("error: " + out.error().message);
      return;
    }
    const std::uint64_t seq = node_.submit(std::move(*out));
    say(fmt::format("sent #{} '{}': awaiting the service's ack", seq, line));
  }

  static void on_line(char* raw) {
    Interactive& self = *g_self;
    if (raw == nullptr) {  // Ctrl-D
      self.quit_ = true;
      return;
    }
    std::string line{raw};
    std::free(raw);
    if (line.find_first_not_of(" \t") != std::string::npos) add_history(line.c_str());
    for (const auto& piece : split_commands(line)) {
      self.handle(piece);
      if (self.quit_) break;
    }
  }

  // Candidates for the word being completed: command names first, then ids by context.
  static std::vector<std::string>& candidates() {
    static std::vector<std::string> c;
    return c;
  }
  static char* generate(const char* text, int state) {
    static std::size_t i = 0;
    if (state == 0) i = 0;
    const auto& c = candidates();
    const std::size_t len = std::strlen(text);
    while (i < c.size()) {
      const std::string& s = c[i++];
      if (s.compare(0, len, text) == 0) return ::strdup(s.c_str());
    }
    return nullptr;
  }
  static char** complete(const char* text, int start, int /*end*/) {
    rl_attempted_completion_over = 1;
    auto& c = candidates();
    c.clear();
    const std::string before{rl_line_buffer, static_cast<std::size_t>(start)};
    const auto semi = before.rfind(';');
    const std::string stmt = semi == std::string::npos ? before : before.substr(semi + 1);
    std::vector<std::string> words;
    for (std::size_t p = 0; p < stmt.size();) {
      const auto b = stmt.find_first_not_of(' ', p);
      if (b == std::string::npos) break;
      const auto e = stmt.find(' ', b);
      words.push_back(stmt.substr(b, e == std::string::npos ? std::string::npos : e - b));
      p = e == std::string::npos ? stmt.size() : e;
    }
    const Model& m = g_self->model_;
    if (words.empty()) {
      c = command_names();
    } else {
      const std::string& verb = words[0];
      if (verb == "identify") {
        if (words.size() == 1) {
          for (const auto& r : m.requests()) c.push_back(r.object);
        } else {
          c = {"ied", "inert"};
        }
      } else if (verb == "monitor") {
        c = {"rect"};
      } else if (verb == "help") {
        c = command_names();
      } else if (verb == "live") {
        c = {"on", "off"};
      } else if (verb == "reorganize") {
        c = {"full", "partial"};
      } else if (verb == "pin" && words.size() == 1) {
        for (const auto& [g, info] : m.goals()) c.push_back(std::to_string(g));
      } else if (verb == "unpin" || verb == "achieved" || verb == "failed") {
        for (const auto& [g, info] : m.goals()) c.push_back(std::to_string(g));
      } else if (verb == "wait") {
        for (const auto& [g, info] : m.goals()) c.push_back(info.goal.cls.value());
      } else {
        for (const auto& [a, info] : m.agents()) c.push_back(a);
        if (verb == "possesses" && words.size() == 2) {
          c.clear();
          if (auto it = m.agents().find(words[1]); it != m.agents().end()) {
            for (const auto& [cap, v] : it->second.possesses) c.push_back(cap);
          }
        }
      }
    }
    return rl_completion_matches(text, &Interactive::generate);
  }

  const Options& options_;
  Model& model_;
  dds::ConsoleNode& node_;
  bool tty_ = false;
  bool live_ = false;
  bool quit_ = false;
  bool stdin_open_ = true;
  int exit_code_ = kExitOk;
  std::string prompt_;
  std::string last_output_;
};

}  // namespace

int run_interactive(const Options& options) {
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGPIPE, SIG_IGN);
  Model model{options.node.agent_id, now_ms(), options.vocabulary, options.org_path};
  auto node = dds::ConsoleNode::create(options.node, model);
  if (!node) {
    std::fprintf(stderr, "cadre-console: %s\n", node.error().message.c_str());
    return node.error().code == ErrorCode::kInvalidInput ? kExitBadInput : kExitDds;
  }
  Interactive session{options, model, **node, ::isatty(STDIN_FILENO) == 1};
  return session.run();
}

}  // namespace cadre::console::app
