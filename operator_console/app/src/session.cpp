#include "session.hpp"

#include <chrono>
#include <cstdio>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cadre/console/command.hpp"
#include "cadre/console/script.hpp"
#include "cadre/console/views.hpp"

namespace cadre::console::app {

std::int64_t now_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(steady_clock::now().time_since_epoch()).count();
}

namespace {

using nlohmann::json;

class Batch {
 public:
  Batch(const Options& o, Model& m, dds::ConsoleNode& n) : options_(o), model_(m), node_(n) {}

  // Polls until `done` or the deadline; false on timeout or a DDS failure (dds_failed_).
  template <typename Fn>
  bool follow_until(std::int64_t deadline, Fn&& done) {
    while (true) {
      if (auto ok = node_.poll(now_ms()); !ok) {
        dds_error_ = ok.error().message;
        return false;
      }
      auto_answer();
      if (done()) return true;
      if (now_ms() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds{20});
    }
  }

  // A primary, then the state it publishes: until nothing changed for 300 ms (bounded).
  bool start() {
    const std::int64_t deadline = now_ms() + options_.wait_ms;
    if (!follow_until(deadline, [&] { return model_.primary().has_value(); })) return false;
    std::uint64_t seen = model_.version();
    std::int64_t quiet_since = now_ms();
    follow_until(std::min(deadline, now_ms() + 3000), [&] {
      if (model_.version() != seen) {
        seen = model_.version();
        quiet_since = now_ms();
      }
      return now_ms() - quiet_since >= 300;
    });
    return true;
  }

  void out_text(const std::string& s) {
    std::fputs(s.c_str(), stdout);
    if (!s.empty() && s.back() != '\n') std::fputc('\n', stdout);
    std::fflush(stdout);
  }
  void out_json(const json& j) { out_text(j.dump()); }

  int error(int code, const std::string& line, const std::string& message) {
    const std::string text = where_.empty() ? message : fmt::format("{}: {}", where_, message);
    if (options_.json) {
      json j{{"command", line}, {"error", message}, {"exit", code}};
      if (!where_.empty()) j["where"] = where_;
      out_json(j);
    } else {
      std::fprintf(stderr, "cadre-console: %s\n", text.c_str());
    }
    return code;
  }

  // Where the running command is ("FILE:LINE", "--exec command N"): its errors say so.
  void at(std::string where) { where_ = std::move(where); }

  // The autoanswer rules: every pending request a rule covers is answered once, without
  // blocking (the node sends commands one at a time, in order); outcomes are printed as they come.
  void auto_answer() {
    if (in_auto_answer_) return;
    in_auto_answer_ = true;
    for (auto& [request, ied] : auto_.due(model_)) {
      const std::string line = fmt::format("identify {} {}", request.object, ied ? "ied" : "inert");
      auto out = plan(model_, Command{IdentifyCmd{request.object, ied}}, "autoanswer: " + line);
      if (!out) {
        report_auto(line, 0, "not sent: " + out.error().message);
        continue;
      }
      const std::uint64_t seq = node_.submit(std::move(*out));
      auto_pending_.emplace_back(seq, line);
      report_auto(line, seq, "sent");
    }
    std::erase_if(auto_pending_, [&](const auto& p) {
      auto o = node_.outcome(p.first);
      if (!o) return false;
      report_auto(p.second, p.first, o->rejected ? "rejected: " + o->reason : "applied");
      return true;
    });
    in_auto_answer_ = false;
  }

  void report_auto(const std::string& line, std::uint64_t seq, const std::string& what) {
    if (options_.json) {
      out_json({{"autoanswer", line}, {"seq", seq}, {"result", what}});
    } else {
      out_text(seq == 0 ? fmt::format("autoanswer '{}': {}", line, what)
                        : fmt::format("autoanswer #{} '{}': {}", seq, line, what));
    }
  }

  ViewOptions view_options() const {
    ViewOptions v;
    v.map_width = options_.map_width > 0 ? options_.map_width : 60;
    v.map_height = options_.map_height;
    v.in_flight = node_.in_flight();
    v.console_id = node_.console_id();
    v.events = 0;
    return v;
  }

  // One command line; kExitOk to go on, or the exit code. `quit` sets quit_.
  int run(const std::string& line) {
    auto parsed = parse_command(line);
    if (!parsed) return error(kExitBadInput, line, parsed.error().message);
    const Command& c = *parsed;
    if (std::holds_alternative<EmptyCmd>(c) || std::holds_alternative<LiveCmd>(c)) return kExitOk;
    if (std::holds_alternative<QuitCmd>(c)) {
      quit_ = true;
      return kExitOk;
    }
    if (const auto* h = std::get_if<HelpCmd>(&c)) {
      auto text = help_text(h->topic);
      if (options_.json) {
        out_json({{"command", line}, {"help", *text}});
      } else {
        out_text(*text);
      }
      return kExitOk;
    }
    if (const auto* s = std::get_if<ShowCmd>(&c)) {
      if (options_.json) {
        out_text(render_json(s->view, model_, view_options()));
      } else {
        out_text(render_text(s->view, model_, view_options()));
      }
      return kExitOk;
    }
    if (const auto* s = std::get_if<SleepCmd>(&c)) {
      const std::int64_t until = now_ms() + s->ms;
      follow_until(until, [] { return false; });
      return dds_error_.empty() ? kExitOk : error(kExitDds, line, dds_error_);
    }
    if (const auto* w = std::get_if<WaitCmd>(&c)) {
      const std::int64_t bound = w->within_ms.value_or(options_.wait_ms);
      const WaitProgress progress = WaitProgress::start(model_, *w);
      const bool ok = follow_until(now_ms() + bound, [&] { return progress.met(model_); });
      if (!dds_error_.empty()) return error(kExitDds, line, dds_error_);
      if (!ok) return error(kExitNoPrimary, line, fmt::format("wait: not within {} ms: {}", bound, progress.describe(model_)));
      if (options_.json) {
        out_json({{"command", line}, {"result", "ok"}});
      } else {
        out_text(fmt::format("wait: {}", progress.describe(model_)));
      }
      return kExitOk;
    }
    if (const auto* a = std::get_if<AutoAnswerCmd>(&c)) {
      auto_.add(*a);
      auto_answer();
      if (options_.json) {
        out_json({{"command", line}, {"result", "ok"}});
      } else {
        out_text(a->off ? std::string{"autoanswer: off"} : fmt::format("autoanswer: '{}' added", line));
      }
      return kExitOk;
    }
    if (const auto* a = std::get_if<AnswerCmd>(&c)) {
      const std::int64_t bound = a->within_ms.value_or(options_.wait_ms);
      std::optional<IdentificationRequest> request;
      const bool found = follow_until(now_ms() + bound, [&] {
        request = pending_request(model_, a->object, auto_.answered());
        return request.has_value();
      });
      if (!dds_error_.empty()) return error(kExitDds, line, dds_error_);
      if (!found) {
        return error(kExitNoPrimary, line,
                     fmt::format("answer: no identification request for {} within {} ms ({} pending)",
                                 a->object == "next" ? std::string{"any object"} : a->object, bound,
                                 model_.requests().size()));
      }
      auto_.answered(request->goal);
      return send(Command{IdentifyCmd{request->object, a->ied}}, line);
    }
    return send(c, line);
  }

  // A command for the service: sent, and its ack awaited (bounded by --wait-ms).
  int send(const Command& c, const std::string& line) {
    if (!model_.primary()) {
      return error(kExitNoPrimary, line, fmt::format("no primary reachable: '{}' not sent", line));
    }
    auto out = plan(model_, c, line);
    if (!out) return error(kExitBadInput, line, out.error().message);
    const std::uint64_t seq = node_.submit(std::move(*out));
    const bool acked = follow_until(now_ms() + options_.wait_ms, [&] { return node_.outcome(seq).has_value(); });
    if (!dds_error_.empty()) return error(kExitDds, line, dds_error_);
    if (!acked) {
      return error(kExitNoPrimary, line,
                   fmt::format("'{}' (#{}) not acknowledged within {} ms{}; it may still be applied", line, seq,
                               options_.wait_ms, model_.primary() ? "" : " (no primary reachable)"));
    }
    const dds::Outcome o = *node_.outcome(seq);
    if (o.rejected) {
      if (options_.json) {
        out_json({{"command", line}, {"seq", seq}, {"result", "rejected"}, {"reason", o.reason}, {"exit", kExitRejected}});
      } else {
        std::fprintf(stderr, "cadre-console: rejected #%llu '%s': %s\n", static_cast<unsigned long long>(seq),
                     line.c_str(), o.reason.c_str());
      }
      return kExitRejected;
    }
    if (options_.json) {
      out_json({{"command", line}, {"seq", seq}, {"result", "applied"}});
    } else {
      out_text(fmt::format("applied #{} '{}'", seq, line));
    }
    return kExitOk;
  }

  [[nodiscard]] bool quit() const { return quit_; }
  [[nodiscard]] const std::string& dds_error() const { return dds_error_; }

 private:
  const Options& options_;
  Model& model_;
  dds::ConsoleNode& node_;
  std::string dds_error_;
  bool quit_ = false;
  std::string where_;
  AutoAnswers auto_;
  std::vector<std::pair<std::uint64_t, std::string>> auto_pending_;  // sent autoanswers awaiting an ack
  bool in_auto_answer_ = false;
};

}  // namespace

int run_batch(const Options& options, const std::vector<std::string>& lines, const std::string& script) {
  // Syntax first: a bad line anywhere sends nothing at all. Errors say where the line is.
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto& l = lines[i];
    if (auto c = parse_command(l); !c) {
      const std::string where = script_location(script, i + 1);
      if (options.json) {
        std::puts(json{{"command", l}, {"where", where}, {"error", c.error().message}, {"exit", kExitBadInput}}
                      .dump()
                      .c_str());
      } else {
        std::fprintf(stderr, "cadre-console: %s: %s\n", where.c_str(), c.error().message.c_str());
      }
      return kExitBadInput;
    }
  }
  Model model{options.node.agent_id, now_ms(), options.vocabulary, options.org_path};
  auto node = dds::ConsoleNode::create(options.node, model);
  if (!node) {
    std::fprintf(stderr, "cadre-console: %s\n", node.error().message.c_str());
    return node.error().code == ErrorCode::kInvalidInput ? kExitBadInput : kExitDds;
  }
  Batch batch{options, model, **node};
  if (!batch.start()) {
    if (!batch.dds_error().empty()) return batch.error(kExitDds, "", batch.dds_error());
    return batch.error(kExitNoPrimary, "", fmt::format("no primary reachable within {} ms", options.wait_ms));
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto& l = lines[i];
    batch.at(script_location(script, i + 1));
    const int rc = batch.run(l);
    if (rc != kExitOk) return rc;
    if (batch.quit()) break;
  }
  return kExitOk;
}

}  // namespace cadre::console::app
