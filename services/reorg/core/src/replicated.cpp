#include "cadre/reorg/replicated.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <type_traits>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/command_codec.hpp"

namespace cadre::reorg {

using nlohmann::json;

// is_leader_source and is_valid_source: command_codec.cpp (both command formats use them).

namespace {

constexpr std::string_view kSnapshotFormat = "cadre.replicated.1";

// Never throws: a string that is not UTF-8 is written with U+FFFD in its place.
std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// Whether arrays and objects nest deeper than `limit`, outside strings. Checked before parsing,
// so that a hostile document is refused before a tree is built for it.
bool nests_deeper_than(std::string_view text, std::size_t limit) {
  std::size_t depth = 0;
  bool in_string = false;
  bool escaped = false;
  for (char ch : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (ch == '\\') {
        escaped = true;
      } else if (ch == '"') {
        in_string = false;
      }
      continue;
    }
    if (ch == '"') {
      in_string = true;
    } else if (ch == '[' || ch == '{') {
      if (++depth > limit) return true;
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;
    }
  }
  return false;
}

Result<json> parse(std::string_view bytes, std::string_view what) {
  if (nests_deeper_than(bytes, kMaxCommandDepth)) {
    return fail(ErrorCode::kTooLarge, "{}: arrays and objects nest deeper than {}", what, kMaxCommandDepth);
  }
  try {
    return json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    return fail(ErrorCode::kInvalidInput, "{}: not JSON: {}", what, e.what());
  }
}

// --- reading fields: every error names where ------------------------------------------------
Result<const json*> field(const json& obj, std::string_view key, std::string_view where) {
  auto it = obj.find(key);
  if (it == obj.end()) return fail(ErrorCode::kInvalidInput, "{}: missing key '{}'", where, key);
  return &*it;
}
Result<std::uint64_t> u64_field(const json& obj, std::string_view key, std::string_view where) {
  auto f = field(obj, key, where);
  if (!f) return std::unexpected(f.error());
  if (!(*f)->is_number_unsigned()) {
    return fail(ErrorCode::kInvalidInput, "{}: '{}' must be a non-negative integer", where, key);
  }
  return (*f)->get<std::uint64_t>();
}
Result<std::int64_t> i64_field(const json& obj, std::string_view key, std::string_view where) {
  auto f = field(obj, key, where);
  if (!f) return std::unexpected(f.error());
  const json& v = **f;
  // A non-negative number is parsed as unsigned: it must fit.
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    return fail(ErrorCode::kInvalidInput, "{}: '{}' is out of range", where, key);
  }
  if (!v.is_number_integer()) return fail(ErrorCode::kInvalidInput, "{}: '{}' must be an integer", where, key);
  return v.get<std::int64_t>();
}
Result<const json*> array_field(const json& obj, std::string_view key, std::string_view where) {
  auto f = field(obj, key, where);
  if (!f) return std::unexpected(f.error());
  if (!(*f)->is_array()) return fail(ErrorCode::kInvalidInput, "{}: '{}' must be a list", where, key);
  return *f;
}
Result<void> object_with(const json& obj, std::initializer_list<std::string_view> keys, std::string_view where) {
  if (!obj.is_object()) return fail(ErrorCode::kInvalidInput, "{}: expected an object", where);
  for (const auto& item : obj.items()) {
    const std::string& key = item.key();
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      return fail(ErrorCode::kInvalidInput, "{}: unknown key '{}'", where, key);
    }
  }
  return {};
}

#define CADRE_REPLICATED_TRY(var, expr)                 \
  auto var##_r = (expr);                                \
  if (!var##_r) return std::unexpected(var##_r.error()); \
  auto var = std::move(*var##_r)

Result<void> check(const Retention& r) {
  if (r.final_age_ms < 0) return fail(ErrorCode::kInvalidInput, "retention: final_age_ms must be >= 0");
  if (r.sender_expiry_ms < 1) return fail(ErrorCode::kInvalidInput, "retention: sender_expiry_ms must be >= 1");
  if (r.max_senders < 1) return fail(ErrorCode::kInvalidInput, "retention: max_senders must be >= 1");
  return {};
}

// A sender id for a log line: as it is when valid, else only its length.
std::string printable(const std::string& source) {
  return is_valid_source(source) ? fmt::format("'{}'", source) : fmt::format("(a bad sender id of {} bytes)", source.size());
}

class Fnv1a {  // as digest.cpp's, for ReplicaDigests
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= b[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  void text(std::string_view s) {
    number(s.size());
    bytes(s.data(), s.size());
  }
  template <typename T>
  requires std::is_arithmetic_v<T>
  void number(T v) {
    if constexpr (std::is_floating_point_v<T>) {
      const double d = v == 0.0 ? 0.0 : static_cast<double>(v);
      const auto bits = std::bit_cast<std::uint64_t>(d);
      bytes(&bits, sizeof bits);
    } else {
      const auto wide = static_cast<std::uint64_t>(v);
      bytes(&wide, sizeof wide);
    }
  }
  void value(const Value& v) {
    number(v.index());
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, std::string>) {
            text(x);
          } else if constexpr (std::is_same_v<T, Point>) {
            number(x.x);
            number(x.y);
          } else if constexpr (std::is_same_v<T, Polygon>) {
            number(x.size());
            for (const Point& q : x) {
              number(q.x);
              number(q.y);
            }
          } else {
            number(x);
          }
        },
        v);
  }
  void params(const Params& ps) {
    number(ps.size());
    for (const auto& [name, v] : ps) {
      text(name);
      value(v);
    }
  }
  [[nodiscard]] std::uint64_t done() const { return h_ == 0 ? 1 : h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace

// --- commands ---------------------------------------------------------------------------------

std::string encode_command(const Command& c) { return encode_command_binary(c); }

Result<Command> decode_command(std::string_view bytes) {
  if (!bytes.empty()) {
    const auto first = static_cast<unsigned char>(bytes.front());
    if (first == kCommandBinaryV1) return decode_command_binary(bytes);
    if (first >= 0xB0 && first <= 0xBF) {
      return fail(ErrorCode::kInvalidInput, "command: format byte {:#04x} is a binary version this replica does not know",
                  first);
    }
  }
  return decode_command_json(bytes);
}

// The JSON format: what encode_command wrote before the binary format; journals keep it.
std::string encode_command_json(const Command& c) {
  json inputs = json::array();
  for (const Envelope& e : c.inputs) {
    json one{{"source", e.source}, {"incarnation", e.incarnation}, {"seq", e.seq}, {"input", encode(e.input)}};
    if (!e.note.empty()) one["note"] = e.note;
    if (e.note_rejects) one["note_rejects"] = true;
    inputs.push_back(std::move(one));
  }
  return dump({{"term", c.term}, {"time_ms", c.time_ms}, {"inputs", std::move(inputs)}});
}

Result<Command> decode_command_json(std::string_view bytes) {
  if (bytes.size() > kMaxCommandBytes) {
    return fail(ErrorCode::kTooLarge, "command: {} bytes, more than {}", bytes.size(), kMaxCommandBytes);
  }
  CADRE_REPLICATED_TRY(j, parse(bytes, "command"));
  if (auto ok = object_with(j, {"term", "time_ms", "inputs"}, "command"); !ok) return std::unexpected(ok.error());
  Command c;
  CADRE_REPLICATED_TRY(term, u64_field(j, "term", "command"));
  CADRE_REPLICATED_TRY(time_ms, i64_field(j, "time_ms", "command"));
  CADRE_REPLICATED_TRY(inputs, array_field(j, "inputs", "command"));
  c.term = term;
  c.time_ms = time_ms;
  if (inputs->size() > kMaxInputsPerCommand) {
    return fail(ErrorCode::kTooLarge, "command: {} inputs, more than {}", inputs->size(), kMaxInputsPerCommand);
  }
  c.inputs.reserve(inputs->size());
  for (std::size_t i = 0; i < inputs->size(); ++i) {
    const json& e = (*inputs)[i];
    const std::string where = fmt::format("inputs[{}]", i);
    if (auto ok = object_with(e, {"source", "incarnation", "seq", "input", "note", "note_rejects"}, where); !ok) {
      return std::unexpected(ok.error());
    }
    CADRE_REPLICATED_TRY(source_j, field(e, "source", where));
    if (!source_j->is_string()) return fail(ErrorCode::kInvalidInput, "{}: 'source' must be a string", where);
    const auto& source = source_j->get_ref<const std::string&>();
    if (!is_valid_source(source)) {
      return fail(ErrorCode::kInvalidInput, "{}: 'source' must have 1 to {} bytes and no control characters ({} bytes)",
                  where, kMaxSourceLength, source.size());
    }
    CADRE_REPLICATED_TRY(incarnation, u64_field(e, "incarnation", where));
    CADRE_REPLICATED_TRY(seq, u64_field(e, "seq", where));
    if (seq == 0) return fail(ErrorCode::kInvalidInput, "{}: 'seq' starts at 1", where);
    CADRE_REPLICATED_TRY(input_j, field(e, "input", where));
    auto input = decode_input(*input_j);
    if (!input) return fail(ErrorCode::kInvalidInput, "{}.input: {}", where, input.error().message);
    std::string note;
    if (e.contains("note")) {
      const json& n = e.at("note");
      if (!n.is_string() || n.get_ref<const std::string&>().empty() || !is_valid_note(n.get_ref<const std::string&>())) {
        return fail(ErrorCode::kInvalidInput, "{}: 'note' must be a string of 1 to {} bytes", where, kMaxNoteBytes);
      }
      note = n.get<std::string>();
    }
    bool note_rejects = false;
    if (e.contains("note_rejects")) {
      const json& r = e.at("note_rejects");
      if (!r.is_boolean() || note.empty()) {
        return fail(ErrorCode::kInvalidInput, "{}: 'note_rejects' must be a boolean, with a 'note'", where);
      }
      note_rejects = r.get<bool>();
    }
    c.inputs.push_back(Envelope{source, seq, std::move(*input), incarnation, std::move(note), note_rejects});
  }
  return c;
}

// --- the state --------------------------------------------------------------------------------

// What one command collects as it goes: Applied::acks by source (one per sender), and the goals
// it unpinned.
struct ReplicatedState::InCommand {
  std::map<std::string, std::size_t, std::less<>> at;
  std::vector<GoalId> unpinned;
  Ack& of(Applied& out, const std::string& source, std::uint64_t term) {
    auto [it, added] = at.try_emplace(source, out.acks.size());
    if (added) {
      Ack a;
      a.source = source;
      a.term = term;
      out.acks.push_back(std::move(a));
    }
    return out.acks[it->second];
  }
};

Result<ReplicatedState> ReplicatedState::start(const Organization& org, const std::vector<Agent>& team,
                                               Retention retention) {
  if (auto ok = check(retention); !ok) return std::unexpected(ok.error());
  ControlComponent cc{org};
  for (const Agent& a : team) {
    if (auto ok = cc.add_agent(a); !ok) return std::unexpected(ok.error());
  }
  auto report = cc.start();
  if (!report) return std::unexpected(report.error());
  ReplicatedState s{std::move(cc), retention};
  s.objects_ = ObjectTable{org.objects};
  s.note_finals(report->goals.changed);
  return s;
}

std::optional<SenderRecord> ReplicatedState::sender(const std::string& source) const {
  auto it = senders_.find(source);
  if (it == senders_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::pair<GoalId, std::int64_t>> ReplicatedState::retained() const {
  std::vector<std::pair<GoalId, std::int64_t>> out;
  out.reserve(queued_.size());
  for (const auto& entry : finals_) {
    if (queued_.contains(entry.first)) out.push_back(entry);
  }
  return out;
}

Result<Applied> ReplicatedState::apply(const Command& c, std::uint64_t index) {
  if (index <= applied_index_) {
    return fail(ErrorCode::kConflict, "command at log index {} does not follow the applied index {}", index,
                applied_index_);
  }
  CADRE_EXPECTS(!control_.has_deferred());  // every command ends with its reasoning step
  applied_index_ = index;
  clock_ms_ = std::max(clock_ms_, c.time_ms);
  Applied out;
  expire_senders(c.term, out);
  InCommand in;
  for (const Envelope& e : c.inputs) intake(e, c.term, out, in);
  out.report = control_.flush();
  note_finals(out.report.goals.changed);
  requeue(in.unpinned);
  retain(out);
  return out;
}

// An event about a known object goes on with the object table's position estimate.
Result<void> ReplicatedState::defer_refined(const Input& input) {
  if (const auto* e = std::get_if<AppEvent>(&input)) {
    if (auto r = objects_.refined(*e)) return control_.defer(Input{std::move(*r)});
  }
  return control_.defer(input);
}

void ReplicatedState::intake(const Envelope& e, std::uint64_t term, Applied& out, InCommand& in) {
  Ack& ack = in.of(out, e.source, term);  // out.acks does not grow again in this call
  const auto refuse = [&](std::string reason, std::uint64_t min_incarnation) {
    out.log.push_back(fmt::format("refused input {} (incarnation {}) of {}: {}", e.seq, e.incarnation,
                                  printable(e.source), reason));
    ack.rejected_seq = e.seq;
    ack.reason = std::move(reason);
    ack.min_incarnation = std::max(ack.min_incarnation, min_incarnation);
    if (auto it = senders_.find(e.source); it != senders_.end()) {
      ack.incarnation = it->second.incarnation;
      ack.watermark = it->second.watermark;
    } else {
      ack.incarnation = e.incarnation;
      ack.watermark = 0;
    }
  };
  if (!is_valid_source(e.source)) {
    refuse(fmt::format("a sender id must have 1 to {} bytes and no control characters", kMaxSourceLength), 0);
    return;
  }
  if (e.seq == 0) {
    refuse("sequence numbers start at 1", 0);
    return;
  }
  auto it = senders_.find(e.source);
  if (it == senders_.end()) {
    if (is_leader_source(e.source)) {
      if (e.incarnation < term) {
        refuse(fmt::format("a leader's input of term {} in a command of term {}, from a source not known", e.incarnation,
                           term),
               term - 1);
        return;
      }
    } else if (expiry_floor_ > 0 && e.incarnation <= expiry_floor_) {
      refuse(fmt::format("the sender is not known (new, or forgotten) and incarnation {} is at or below the expiry "
                         "floor {}: start a new incarnation above it",
                         e.incarnation, expiry_floor_),
             expiry_floor_);
      return;
    }
    it = admit(e, term, out);
  } else if (e.incarnation < it->second.incarnation) {
    refuse(fmt::format("incarnation {} is older than the current {}", e.incarnation, it->second.incarnation),
           it->second.incarnation - 1);
    return;
  } else if (e.incarnation > it->second.incarnation) {
    it->second.incarnation = e.incarnation;  // a new incarnation numbers from 1 again
    it->second.watermark = 0;
  }
  SenderRecord& rec = it->second;
  touch(rec, it->first);
  if (e.seq > rec.watermark + 1) {
    out.log.push_back(fmt::format("gap: input {} (incarnation {}) of {} waits for {}", e.seq, e.incarnation,
                                  printable(e.source), rec.watermark + 1));
  } else if (e.seq == rec.watermark + 1) {
    rec.watermark = e.seq;
    if (!e.note.empty()) {
      out.log.push_back(fmt::format("input {} of {}: {}", e.seq, printable(e.source), e.note));
      if (e.note_rejects) {
        ack.rejected_seq = e.seq;
        ack.reason = e.note;
      }
    } else if (const auto* report = std::get_if<AppEvent>(&e.input); report != nullptr && objects_.is_report(*report)) {
      // One object per physical thing: a known object's report goes no further.
      auto a = objects_.associate(*report, e.source);
      if (!a) {
        out.log.push_back(fmt::format("rejected input {} (incarnation {}) of {}: {}", e.seq, e.incarnation,
                                      printable(e.source), a.error().message));
        ack.rejected_seq = e.seq;
        ack.reason = a.error().message;
      } else {
        out.log.push_back(a->log);
        if (a->event) {
          if (auto ok = control_.defer(Input{std::move(*a->event)}); !ok) {
            out.log.push_back(fmt::format("rejected input {} (incarnation {}) of {}: {}", e.seq, e.incarnation,
                                          printable(e.source), ok.error().message));
            ack.rejected_seq = e.seq;
            ack.reason = ok.error().message;
          }
        }
      }
    } else if (auto ok = defer_refined(e.input); !ok) {
      out.log.push_back(fmt::format("rejected input {} (incarnation {}) of {}: {}", e.seq, e.incarnation,
                                    printable(e.source), ok.error().message));
      ack.rejected_seq = e.seq;
      ack.reason = ok.error().message;
    } else if (const auto* unpin = std::get_if<UnpinGoal>(&e.input)) {
      in.unpinned.push_back(unpin->goal);
    }
  }  // else a duplicate: acknowledged again with the watermark as it is
  ack.incarnation = rec.incarnation;
  ack.watermark = rec.watermark;
}

std::map<std::string, SenderRecord>::iterator ReplicatedState::admit(const Envelope& e, std::uint64_t term,
                                                                      Applied& out) {
  if (senders_.size() >= retention_.max_senders) {
    for (const auto& [seen, source] : by_seen_) {
      auto victim = senders_.find(source);
      if (exempt(victim->first, victim->second, term)) continue;
      forget_sender(victim, out, fmt::format("{} senders are known, the most allowed; it was seen least recently",
                                             senders_.size()));
      break;  // by_seen_ changed: stop iterating it
    }
  }
  auto it = senders_.emplace(e.source, SenderRecord{e.incarnation, 0, clock_ms_}).first;
  by_seen_.emplace(clock_ms_, e.source);
  return it;
}

void ReplicatedState::forget_sender(std::map<std::string, SenderRecord>::iterator it, Applied& out,
                                    std::string_view why) {
  const SenderRecord& r = it->second;
  expiry_floor_ = std::max(expiry_floor_, static_cast<std::uint64_t>(clock_ms_));
  // A sender whose incarnations run ahead of the leader's clock: the floor covers them too.
  if (!is_leader_source(it->first)) expiry_floor_ = std::max(expiry_floor_, r.incarnation);
  out.log.push_back(fmt::format("forgot sender '{}' (incarnation {}, watermark {}, last seen {}): {}; expiry floor {}",
                                it->first, r.incarnation, r.watermark, r.last_seen_ms, why, expiry_floor_));
  by_seen_.erase({r.last_seen_ms, it->first});
  senders_.erase(it);
}

bool ReplicatedState::exempt(const std::string& source, const SenderRecord& r, std::uint64_t term) const {
  return is_leader_source(source) && r.incarnation >= term;
}

void ReplicatedState::expire_senders(std::uint64_t term, Applied& out) {
  // by_seen_ is in last-seen order: only the expired prefix is looked at (and the current
  // leader's sources in it, which stay).
  for (auto it = by_seen_.begin(); it != by_seen_.end() && clock_ms_ - it->first >= retention_.sender_expiry_ms;) {
    auto rec = senders_.find(it->second);
    CADRE_EXPECTS(rec != senders_.end());
    ++it;  // forget_sender erases the entry
    if (!exempt(rec->first, rec->second, term)) {
      forget_sender(rec, out, fmt::format("unseen for {} ms", clock_ms_ - rec->second.last_seen_ms));
    }
  }
}

void ReplicatedState::touch(SenderRecord& r, const std::string& source) {
  if (r.last_seen_ms == clock_ms_) return;
  by_seen_.erase({r.last_seen_ms, source});
  r.last_seen_ms = clock_ms_;
  by_seen_.emplace(clock_ms_, source);
}

void ReplicatedState::note_finals(const std::vector<GoalId>& changed) {
  for (GoalId id : changed) {  // in id order
    const GoalInstance* g = control_.goals().find(id);
    if (g == nullptr || !is_final(g->state)) continue;
    if (queued_.insert(id).second) finals_.emplace_back(id, clock_ms_);
  }
}

// A final instance that was kept because it was pinned (it and its final ancestors stay
// uncounted) can go once unpinned: its highest final ancestor, whose subtree holds it, is
// counted again from now.
void ReplicatedState::requeue(const std::vector<GoalId>& unpinned) {
  const GoalTree& tree = control_.goals();
  for (GoalId id : unpinned) {
    const GoalInstance* g = tree.find(id);
    if (g == nullptr || !is_final(g->state)) continue;
    while (g->parent) {
      const GoalInstance* parent = tree.find(*g->parent);
      if (!is_final(parent->state)) break;
      g = parent;
    }
    if (queued_.insert(g->id).second) finals_.emplace_back(g->id, clock_ms_);
  }
}

void ReplicatedState::retain(Applied& out) {
  for (;;) {
    while (!finals_.empty() && !queued_.contains(finals_.front().first)) finals_.pop_front();
    if (finals_.empty()) break;
    const auto [id, since] = finals_.front();
    const bool too_many = queued_.size() > retention_.final_goals;
    const bool too_old = clock_ms_ - since > retention_.final_age_ms;
    if (!too_many && !too_old) break;
    finals_.pop_front();
    queued_.erase(id);
    // What stays of its subtree (needed by the goal model) is no longer counted; it leaves with
    // the subtree of an ancestor that goes later.
    const std::array<GoalId, 1> one{id};
    for (GoalInstance& g : control_.forget_final(one)) {
      queued_.erase(g.id);
      out.archived.push_back(std::move(g));
    }
  }
}

// --- snapshots --------------------------------------------------------------------------------

std::string ReplicatedState::snapshot() const {
  json senders = json::array();
  for (const auto& [source, r] : senders_) {
    senders.push_back(
        {{"source", source}, {"incarnation", r.incarnation}, {"watermark", r.watermark}, {"last_seen_ms", r.last_seen_ms}});
  }
  json finals = json::array();
  for (const auto& [id, since] : retained()) finals.push_back(json::array({id.value, since}));
  return dump({{"format", kSnapshotFormat},
               {"applied_index", applied_index_},
               {"clock_ms", clock_ms_},
               {"expiry_floor", expiry_floor_},
               {"senders", std::move(senders)},
               {"finals", std::move(finals)},
               {"objects", objects_.encode()},
               {"control", encode(control_.state())}});
}

Result<ReplicatedState> ReplicatedState::restore(const Organization& org, std::string_view bytes, Retention retention) {
  if (auto ok = check(retention); !ok) return std::unexpected(ok.error());
  CADRE_REPLICATED_TRY(j, parse(bytes, "snapshot"));
  if (auto ok = object_with(j, {"format", "applied_index", "clock_ms", "expiry_floor", "senders", "finals", "objects",
                                "control"},
                            "snapshot");
      !ok) {
    return std::unexpected(ok.error());
  }
  CADRE_REPLICATED_TRY(format, field(j, "format", "snapshot"));
  if (!format->is_string() || format->get_ref<const std::string&>() != kSnapshotFormat) {
    return fail(ErrorCode::kInvalidInput, "snapshot: 'format' must be \"{}\"", kSnapshotFormat);
  }
  CADRE_REPLICATED_TRY(applied_index, u64_field(j, "applied_index", "snapshot"));
  CADRE_REPLICATED_TRY(clock_ms, i64_field(j, "clock_ms", "snapshot"));
  CADRE_REPLICATED_TRY(floor, u64_field(j, "expiry_floor", "snapshot"));
  if (clock_ms < 0) return fail(ErrorCode::kInvalidInput, "snapshot: 'clock_ms' must be >= 0");
  CADRE_REPLICATED_TRY(control_j, field(j, "control", "snapshot"));
  auto state = decode_state(*control_j);
  if (!state) return fail(ErrorCode::kInvalidInput, "snapshot: control: {}", state.error().message);
  auto cc = ControlComponent::restore(org, std::move(*state));
  if (!cc) return fail(cc.error().code, "snapshot: control: {}", cc.error().message);
  if (!cc->started()) return fail(ErrorCode::kInvalidInput, "snapshot: the organization has not started");

  ReplicatedState s{std::move(*cc), retention};
  s.objects_ = ObjectTable{org.objects};
  if (j.contains("objects")) {  // (snapshots written before the object table have none)
    auto objects = ObjectTable::decode(org.objects, j.at("objects"));
    if (!objects) return fail(ErrorCode::kInvalidInput, "snapshot: {}", objects.error().message);
    s.objects_ = std::move(*objects);
  }
  s.applied_index_ = applied_index;
  s.clock_ms_ = clock_ms;
  s.expiry_floor_ = floor;
  CADRE_REPLICATED_TRY(senders, array_field(j, "senders", "snapshot"));
  for (std::size_t i = 0; i < senders->size(); ++i) {
    const json& r = (*senders)[i];
    const std::string where = fmt::format("snapshot: senders[{}]", i);
    if (auto ok = object_with(r, {"source", "incarnation", "watermark", "last_seen_ms"}, where); !ok) {
      return std::unexpected(ok.error());
    }
    CADRE_REPLICATED_TRY(source_j, field(r, "source", where));
    if (!source_j->is_string() || !is_valid_source(source_j->get_ref<const std::string&>())) {
      return fail(ErrorCode::kInvalidInput, "{}: 'source' must be a sender id", where);
    }
    CADRE_REPLICATED_TRY(incarnation, u64_field(r, "incarnation", where));
    CADRE_REPLICATED_TRY(watermark, u64_field(r, "watermark", where));
    CADRE_REPLICATED_TRY(last_seen, i64_field(r, "last_seen_ms", where));
    if (last_seen < 0 || last_seen > clock_ms) {
      return fail(ErrorCode::kInvalidInput, "{}: 'last_seen_ms' {} is outside [0, clock_ms {}]", where, last_seen, clock_ms);
    }
    const std::string& source = source_j->get_ref<const std::string&>();
    if (!s.senders_.emplace(source, SenderRecord{incarnation, watermark, last_seen}).second) {
      return fail(ErrorCode::kInvalidInput, "{}: sender '{}' appears twice", where, source);
    }
    s.by_seen_.emplace(last_seen, source);
  }
  CADRE_REPLICATED_TRY(finals, array_field(j, "finals", "snapshot"));
  std::int64_t previous = 0;
  for (std::size_t i = 0; i < finals->size(); ++i) {
    const json& f = (*finals)[i];
    if (!f.is_array() || f.size() != 2 || !f[0].is_number_unsigned() || !f[1].is_number_integer()) {
      return fail(ErrorCode::kInvalidInput, "snapshot: finals[{}] must be [goal id, time]", i);
    }
    const GoalId id{f[0].get<std::uint64_t>()};
    const auto since = f[1].get<std::int64_t>();
    const GoalInstance* g = s.control_.goals().find(id);
    if (g == nullptr || !is_final(g->state)) {
      return fail(ErrorCode::kInvalidInput, "snapshot: finals[{}] names goal {}, which is not a final goal", i, id);
    }
    if (since < previous || since > clock_ms) {
      return fail(ErrorCode::kInvalidInput, "snapshot: finals[{}] time {} is out of order or after clock_ms", i, since);
    }
    previous = since;
    if (!s.queued_.insert(id).second) return fail(ErrorCode::kInvalidInput, "snapshot: goal {} is in finals twice", id);
    s.finals_.emplace_back(id, since);
  }
  return s;
}

// --- digests ----------------------------------------------------------------------------------

StateDigests digests(const ReplicatedState& s) {
  Fnv1a senders;
  senders.number(s.senders().size());
  for (const auto& [source, r] : s.senders()) {
    senders.text(source);
    senders.number(r.incarnation);
    senders.number(r.watermark);
    senders.number(r.last_seen_ms);
  }
  senders.number(s.expiry_floor());

  Fnv1a state;
  const ControlState cs = s.control().state();
  state.number(cs.goals.size());
  for (const GoalInstance& g : cs.goals) {
    state.number(g.id.value);
    state.text(g.cls.value());
    state.number(static_cast<int>(g.state));
    state.number(g.parent ? g.parent->value : 0);
    state.params(g.params);
  }
  state.number(cs.agents.size());
  for (const AgentRecord& rec : cs.agents) {
    state.text(rec.agent.id.value());
    state.number(rec.live ? 1 : 0);
    state.number(rec.decommissioned ? 1 : 0);
    state.number(rec.agent.possesses.size());
    for (const auto& [cap, v] : rec.agent.possesses) {
      state.text(cap.value());
      state.number(v);
    }
  }
  state.number(cs.assignments.size());
  for (const Assignment& a : cs.assignments) {
    state.number(a.goal.value);
    state.text(a.agent.value());
    state.text(a.role.value());
    state.number(a.potential);
  }
  state.number(cs.next_goal_id.value);
  if (s.objects().policy()) state.text(s.objects().digest_text());
  state.number(cs.pins.size());
  for (const GoalPin& p : cs.pins) {
    state.text(p.goal_class.value());
    state.params(p.match);
    state.text(p.agent.value());
  }
  state.number(cs.role_restrictions.size());
  for (const RoleRestriction& r : cs.role_restrictions) {
    state.text(r.role.value());
    state.number(r.only ? 1 : 0);
    state.number(r.agents.size());
    for (const AgentId& a : r.agents) state.text(a.value());
    state.number(r.types.size());
    for (const AgentTypeId& t : r.types) state.text(t.value());
  }
  state.number(cs.goal_pins.size());
  for (const auto& [goal, agent] : cs.goal_pins) {
    state.number(goal.value);
    state.text(agent.value());
  }
  state.number(cs.potential_when_assigned.size());
  for (const auto& [goal, score] : cs.potential_when_assigned) {
    state.number(goal.value);
    state.number(score);
  }

  Fnv1a retained;
  retained.number(s.applied_index());
  retained.number(s.clock_ms());
  const auto finals = s.retained();
  retained.number(finals.size());
  for (const auto& [id, since] : finals) {
    retained.number(id.value);
    retained.number(since);
  }
  return {senders.done(), state.done(), retained.done()};
}

}  // namespace cadre::reorg
