// The binary command format (command_codec.hpp) and the checks of a command's fields that both
// formats share (is_valid_source, is_valid_note). The JSON format is in replicated.cpp.
#include "cadre/reorg/command_codec.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace cadre::reorg {

bool is_leader_source(std::string_view source) { return source.starts_with(kLeaderSourcePrefix); }

bool is_valid_source(std::string_view source) {
  if (source.empty() || source.size() > kMaxSourceLength) return false;
  for (char ch : source) {
    const auto b = static_cast<unsigned char>(ch);
    if (b < 0x20 || b == 0x7f) return false;
  }
  return true;
}

namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;  // clang 14 (the fuzz build) does not deduce aggregates

// The input kinds and value types of format v1 (fixed: journals hold them).
enum class Kind : std::uint8_t {
  kEvent = 0, kAchieved, kFailed, kAgentJoined, kAgentLost, kPossesses, kDecommission, kReadmit,
  kPin, kUnpin, kForbid, kAllow, kReorganize,
};
constexpr std::uint8_t kLastKind = static_cast<std::uint8_t>(Kind::kReorganize);
enum class Type : std::uint8_t { kBool = 0, kInt, kReal, kString, kPoint, kPolygon };
constexpr std::uint8_t kFlagNote = 1;
constexpr std::uint8_t kFlagNoteRejects = 2;

// Well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF), what a
// JSON parser accepts in a string.
bool valid_utf8(const unsigned char* s, std::size_t n) {
  std::size_t i = 0;
  while (i < n) {
    if (n - i >= 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, s + i, sizeof w);
      if ((w & 0x8080808080808080ULL) == 0) {
        i += 8;
        continue;
      }
    }
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // the second byte's range
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return false;
    }
    if (n - i < len) return false;
    if (s[i + 1] < lo || s[i + 1] > hi) return false;
    for (std::size_t k = 2; k < len; ++k) {
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return false;
    }
    i += len;
  }
  return true;
}
bool valid_utf8(std::string_view s) { return valid_utf8(reinterpret_cast<const unsigned char*>(s.data()), s.size()); }

// What the JSON encoder makes of a string that is not UTF-8 (nlohmann's error_handler_t::replace,
// read back): the same function, so that both encoders give the same command.
std::string replaced(std::string_view s) {
  const std::string text = nlohmann::json(std::string{s}).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  try {
    return nlohmann::json::parse(text).get<std::string>();
  } catch (const nlohmann::json::exception&) {
    return {};  // not reached: nlohmann reads what it wrote
  }
}

// --- writing ----------------------------------------------------------------------------------
class Writer {
 public:
  explicit Writer(std::string& out) : out_(out) {}
  void u8(std::uint8_t b) { out_.push_back(static_cast<char>(b)); }
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      u8(static_cast<std::uint8_t>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    u8(static_cast<std::uint8_t>(v));
  }
  void zigzag(std::int64_t v) {
    varint((static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63));
  }
  void f64(double d) {
    const auto bits = std::bit_cast<std::uint64_t>(d);
    char b[8];
    for (unsigned i = 0; i < 8; ++i) b[i] = static_cast<char>(static_cast<unsigned char>(bits >> (8 * i)));
    out_.append(b, sizeof b);
  }
  // Written as JSON would leave it (U+FFFD for bad bytes).
  void str(std::string_view s) {
    if (valid_utf8(s)) {
      raw(s);
    } else {
      raw(replaced(s));
    }
  }
  void raw(std::string_view s) {
    varint(s.size());
    out_.append(s.data(), s.size());
  }

 private:
  std::string& out_;
};

// A map written as JSON writes an object: each key as JSON leaves it, and where two keys become
// one, the later one's value (a JSON parser keeps the last); in ascending order of the keys.
template <typename Map, typename Key, typename WriteValue>
void write_map(Writer& w, const Map& m, Key key_of, WriteValue value) {
  bool all_valid = true;
  for (const auto& [k, v] : m) all_valid = all_valid && valid_utf8(key_of(k));
  if (all_valid) {
    w.varint(m.size());
    for (const auto& [k, v] : m) {
      w.raw(key_of(k));
      value(v);
    }
    return;
  }
  std::map<std::string, const typename Map::mapped_type*> fixed;
  for (const auto& [k, v] : m) {
    const std::string_view name = key_of(k);
    fixed.insert_or_assign(valid_utf8(name) ? std::string{name} : replaced(name), &v);
  }
  w.varint(fixed.size());
  for (const auto& [k, v] : fixed) {
    w.raw(k);
    value(*v);
  }
}

void write_value(Writer& w, const Value& v) {
  std::visit(Overloaded{
                 [&](bool b) {
                   w.u8(static_cast<std::uint8_t>(Type::kBool));
                   w.u8(b ? 1 : 0);
                 },
                 [&](std::int64_t i) {
                   w.u8(static_cast<std::uint8_t>(Type::kInt));
                   w.zigzag(i);
                 },
                 [&](double d) {
                   w.u8(static_cast<std::uint8_t>(Type::kReal));
                   w.f64(d);
                 },
                 [&](const std::string& s) {
                   w.u8(static_cast<std::uint8_t>(Type::kString));
                   w.str(s);
                 },
                 [&](const Point& p) {
                   w.u8(static_cast<std::uint8_t>(Type::kPoint));
                   w.f64(p.x);
                   w.f64(p.y);
                 },
                 [&](const Polygon& poly) {
                   w.u8(static_cast<std::uint8_t>(Type::kPolygon));
                   w.varint(poly.size());
                   for (const Point& p : poly) {
                     w.f64(p.x);
                     w.f64(p.y);
                   }
                 },
             },
             v);
}

void write_params(Writer& w, const Params& p) {
  write_map(w, p, [](const std::string& k) -> std::string_view { return k; }, [&](const Value& v) { write_value(w, v); });
}

void write_input(Writer& w, const Input& in) {
  auto kind = [&](Kind k) { w.u8(static_cast<std::uint8_t>(k)); };
  std::visit(Overloaded{
                 [&](const AppEvent& e) {
                   kind(Kind::kEvent);
                   w.str(e.cls.value());
                   write_params(w, e.params);
                   w.varint(e.pursued.value);
                 },
                 [&](const GoalAchieved& g) {
                   kind(Kind::kAchieved);
                   w.varint(g.goal.value);
                 },
                 [&](const GoalFailed& g) {
                   kind(Kind::kFailed);
                   w.varint(g.goal.value);
                 },
                 [&](const AgentJoined& a) {
                   kind(Kind::kAgentJoined);
                   w.str(a.agent.id.value());
                   w.varint(a.agent.types.size());
                   for (const auto& t : a.agent.types) w.str(t.value());
                   write_map(
                       w, a.agent.possesses, [](const CapabilityId& c) -> std::string_view { return c.value(); },
                       [&](double d) { w.f64(d); });
                 },
                 [&](const AgentLost& a) {
                   kind(Kind::kAgentLost);
                   w.str(a.agent.value());
                 },
                 [&](const PossessesChanged& p) {
                   kind(Kind::kPossesses);
                   w.str(p.agent.value());
                   w.str(p.capability.value());
                   w.f64(p.value);
                 },
                 [&](const Decommission& d) {
                   kind(Kind::kDecommission);
                   w.str(d.agent.value());
                 },
                 [&](const Readmit& r) {
                   kind(Kind::kReadmit);
                   w.str(r.agent.value());
                 },
                 [&](const PinGoal& p) {
                   kind(Kind::kPin);
                   w.varint(p.goal.value);
                   w.str(p.agent.value());
                 },
                 [&](const UnpinGoal& u) {
                   kind(Kind::kUnpin);
                   w.varint(u.goal.value);
                 },
                 [&](const ForbidRole& f) {
                   kind(Kind::kForbid);
                   w.str(f.role.value());
                   w.str(f.agent.value());
                 },
                 [&](const AllowRole& a) {
                   kind(Kind::kAllow);
                   w.str(a.role.value());
                   w.str(a.agent.value());
                 },
                 [&](const Reorganize& r) {
                   kind(Kind::kReorganize);
                   w.u8(r.mode == ReorgMode::kPartial ? 0 : 1);
                 },
             },
             in);
}

// --- reading ----------------------------------------------------------------------------------
// Every read checks the bytes left first; a failure records its message and returns false, and
// each caller on the way out puts where it was in front of it.
class Reader {
 public:
  explicit Reader(std::string_view b)
      : begin_(reinterpret_cast<const unsigned char*>(b.data())), p_(begin_), end_(begin_ + b.size()) {}

  [[nodiscard]] std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }
  [[nodiscard]] std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }

  bool bad(ErrorCode code, std::string message) {
    error_ = Error{code, std::move(message)};
    return false;
  }
  bool bad(std::string message) { return bad(ErrorCode::kInvalidInput, std::move(message)); }
  bool truncated(std::string_view what) { return bad(fmt::format("{}: the bytes end at {}", what, offset())); }
  // Puts `where` in front of the recorded message.
  bool within(std::string_view where) {
    error_.message = fmt::format("{}: {}", where, error_.message);
    return false;
  }
  [[nodiscard]] Error take_error() { return std::move(error_); }

  bool u8(std::uint8_t& out, std::string_view what) {
    if (p_ == end_) return truncated(what);
    out = *p_++;
    return true;
  }
  bool varint(std::uint64_t& out, std::string_view what) {
    std::uint64_t v = 0;
    for (unsigned shift = 0;; shift += 7) {
      if (p_ == end_) return truncated(what);
      const std::uint8_t b = *p_++;
      if (shift == 63 && b > 1) return bad(fmt::format("{}: the number does not fit 64 bits", what));
      v |= std::uint64_t{b & 0x7fu} << shift;
      if ((b & 0x80) == 0) {
        if (b == 0 && shift != 0) return bad(fmt::format("{}: the number is not in its shortest form", what));
        out = v;
        return true;
      }
    }
  }
  bool zigzag(std::int64_t& out, std::string_view what) {
    std::uint64_t u = 0;
    if (!varint(u, what)) return false;
    out = static_cast<std::int64_t>((u >> 1) ^ (std::uint64_t{0} - (u & 1)));
    return true;
  }
  bool f64(double& out, std::string_view what) {
    if (left() < 8) return truncated(what);
    std::uint64_t bits = 0;
    for (unsigned i = 0; i < 8; ++i) bits |= std::uint64_t{p_[i]} << (8 * i);
    p_ += 8;
    out = std::bit_cast<double>(bits);
    return true;
  }
  bool str(std::string& out, std::string_view what) {
    std::uint64_t n = 0;
    if (!varint(n, what)) return false;
    if (n > left()) return truncated(what);
    const auto len = static_cast<std::size_t>(n);
    if (!valid_utf8(p_, len)) return bad(fmt::format("{}: not UTF-8", what));
    out.assign(reinterpret_cast<const char*>(p_), len);
    p_ += len;
    return true;
  }
  // A count of items of at least `min_bytes` each: no more than the bytes left can hold.
  bool count(std::uint64_t& out, std::size_t min_bytes, std::string_view what) {
    if (!varint(out, what)) return false;
    if (out > left() / min_bytes) return truncated(what);
    return true;
  }

 private:
  const unsigned char* begin_;
  const unsigned char* p_;
  const unsigned char* end_;
  Error error_;
};

bool finite(Reader& r, double d, std::string_view what) {
  if (std::isfinite(d)) return true;
  return r.bad(fmt::format("{} must be finite", what));
}

bool read_point(Reader& r, Point& p) {
  if (!r.f64(p.x, "a point") || !r.f64(p.y, "a point")) return false;
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return r.bad("a point must be finite");
  return true;
}

bool read_value(Reader& r, Value& out) {
  std::uint8_t type = 0;
  if (!r.u8(type, "value type")) return false;
  switch (static_cast<Type>(type)) {
    case Type::kBool: {
      std::uint8_t b = 0;
      if (!r.u8(b, "a bool value")) return false;
      if (b > 1) return r.bad(fmt::format("a bool value is 0 or 1, not {}", b));
      out = b == 1;
      return true;
    }
    case Type::kInt: {
      std::int64_t i = 0;
      if (!r.zigzag(i, "an int value")) return false;
      out = i;
      return true;
    }
    case Type::kReal: {
      double d = 0;
      if (!r.f64(d, "a real value") || !finite(r, d, "a real value")) return false;
      out = d;
      return true;
    }
    case Type::kString: {
      std::string s;
      if (!r.str(s, "a string value")) return false;
      out = std::move(s);
      return true;
    }
    case Type::kPoint: {
      Point p;
      if (!read_point(r, p)) return false;
      out = p;
      return true;
    }
    case Type::kPolygon: {
      std::uint64_t n = 0;
      if (!r.count(n, 16, "a polygon's points")) return false;
      Polygon poly(static_cast<std::size_t>(n));
      for (Point& p : poly) {
        if (!read_point(r, p)) return false;
      }
      out = std::move(poly);
      return true;
    }
  }
  return r.bad(fmt::format("unknown value type {}", type));
}

bool read_params(Reader& r, Params& out) {
  std::uint64_t n = 0;
  if (!r.count(n, 2, "parameters")) return false;
  for (std::uint64_t i = 0; i < n; ++i) {
    std::string name;
    if (!r.str(name, "a parameter's name")) return false;
    if (!out.empty() && !(out.rbegin()->first < name)) {
      return r.bad(fmt::format("parameter '{}' does not follow '{}' (names ascend, once each)", name, out.rbegin()->first));
    }
    Value v;
    if (!read_value(r, v)) return r.within(fmt::format("parameter '{}'", name));
    out.emplace_hint(out.end(), std::move(name), std::move(v));
  }
  return true;
}

bool read_agent(Reader& r, Agent& a) {
  std::string id;
  if (!r.str(id, "'id'")) return false;
  a.id = AgentId{std::move(id)};
  std::uint64_t n = 0;
  if (!r.count(n, 1, "'types'")) return false;
  a.types.reserve(static_cast<std::size_t>(n));
  for (std::uint64_t i = 0; i < n; ++i) {
    std::string t;
    if (!r.str(t, "'types'")) return false;
    a.types.emplace_back(std::move(t));
  }
  if (!r.count(n, 9, "'possesses'")) return false;
  for (std::uint64_t i = 0; i < n; ++i) {
    std::string cap;
    double d = 0;
    if (!r.str(cap, "'possesses'") || !r.f64(d, "'possesses'")) return false;
    if (!a.possesses.empty() && !(a.possesses.rbegin()->first.value() < cap)) {
      return r.bad(fmt::format("'possesses.{}' does not follow '{}' (capabilities ascend, once each)", cap,
                               a.possesses.rbegin()->first.value()));
    }
    if (!(d >= 0.0 && d <= 1.0)) return r.bad(fmt::format("'possesses.{}' = {} is outside [0, 1]", cap, d));
    a.possesses.emplace_hint(a.possesses.end(), CapabilityId{std::move(cap)}, d);
  }
  return true;
}

bool read_goal(Reader& r, GoalId& g) { return r.varint(g.value, "'goal'"); }

template <typename Id>
bool read_id(Reader& r, Id& id, std::string_view what) {
  std::string s;
  if (!r.str(s, what)) return false;
  id = Id{std::move(s)};
  return true;
}

bool read_input(Reader& r, Input& out) {
  std::uint8_t k = 0;
  if (!r.u8(k, "'kind'")) return false;
  if (k > kLastKind) return r.bad(fmt::format("unknown input kind {}", k));
  switch (static_cast<Kind>(k)) {
    case Kind::kEvent: {
      AppEvent e;
      if (!read_id(r, e.cls, "'event'") || !read_params(r, e.params) || !read_goal(r, e.pursued)) return false;
      out = std::move(e);
      return true;
    }
    case Kind::kAchieved: {
      GoalAchieved g;
      if (!read_goal(r, g.goal)) return false;
      out = g;
      return true;
    }
    case Kind::kFailed: {
      GoalFailed g;
      if (!read_goal(r, g.goal)) return false;
      out = g;
      return true;
    }
    case Kind::kAgentJoined: {
      AgentJoined a;
      if (!read_agent(r, a.agent)) return r.within("'agent'");
      out = std::move(a);
      return true;
    }
    case Kind::kAgentLost: {
      AgentLost a;
      if (!read_id(r, a.agent, "'agent'")) return false;
      out = std::move(a);
      return true;
    }
    case Kind::kPossesses: {
      PossessesChanged p;
      if (!read_id(r, p.agent, "'agent'") || !read_id(r, p.capability, "'capability'") ||
          !r.f64(p.value, "'value'") || !finite(r, p.value, "'value'")) {
        return false;
      }
      out = std::move(p);
      return true;
    }
    case Kind::kDecommission: {
      Decommission d;
      if (!read_id(r, d.agent, "'agent'")) return false;
      out = std::move(d);
      return true;
    }
    case Kind::kReadmit: {
      Readmit d;
      if (!read_id(r, d.agent, "'agent'")) return false;
      out = std::move(d);
      return true;
    }
    case Kind::kPin: {
      PinGoal p;
      if (!read_goal(r, p.goal) || !read_id(r, p.agent, "'agent'")) return false;
      out = std::move(p);
      return true;
    }
    case Kind::kUnpin: {
      UnpinGoal u;
      if (!read_goal(r, u.goal)) return false;
      out = u;
      return true;
    }
    case Kind::kForbid: {
      ForbidRole f;
      if (!read_id(r, f.role, "'role'") || !read_id(r, f.agent, "'agent'")) return false;
      out = std::move(f);
      return true;
    }
    case Kind::kAllow: {
      AllowRole a;
      if (!read_id(r, a.role, "'role'") || !read_id(r, a.agent, "'agent'")) return false;
      out = std::move(a);
      return true;
    }
    case Kind::kReorganize: {
      std::uint8_t m = 0;
      if (!r.u8(m, "'mode'")) return false;
      if (m > 1) return r.bad("mode must be partial or full");
      out = Reorganize{m == 0 ? ReorgMode::kPartial : ReorgMode::kFull};
      return true;
    }
  }
  return r.bad(fmt::format("unknown input kind {}", k));  // not reached: k <= kLastKind
}

// The fields of an envelope before its input.
bool read_envelope_fields(Reader& r, Envelope& e) {
  if (!r.str(e.source, "'source'")) return false;
  if (!is_valid_source(e.source)) {
    return r.bad(fmt::format("'source' must have 1 to {} bytes and no control characters ({} bytes)", kMaxSourceLength,
                             e.source.size()));
  }
  if (!r.varint(e.incarnation, "'incarnation'") || !r.varint(e.seq, "'seq'")) return false;
  if (e.seq == 0) return r.bad("'seq' starts at 1");
  std::uint8_t flags = 0;
  if (!r.u8(flags, "flags")) return false;
  if ((flags & ~(kFlagNote | kFlagNoteRejects)) != 0) return r.bad(fmt::format("unknown flags {:#x}", flags));
  if ((flags & kFlagNote) != 0) {
    if (!r.str(e.note, "'note'")) return false;
    if (e.note.empty() || !is_valid_note(e.note)) {
      return r.bad(fmt::format("'note' must be a string of 1 to {} bytes", kMaxNoteBytes));
    }
  }
  if ((flags & kFlagNoteRejects) != 0) {
    if (e.note.empty()) return r.bad("'note_rejects' must be a boolean, with a 'note'");
    e.note_rejects = true;
  }
  return true;
}

// Envelope i; a failure says "inputs[i]: ..." or "inputs[i].input: ...", as the JSON reader does.
bool read_envelope(Reader& r, Envelope& e, std::size_t i) {
  if (!read_envelope_fields(r, e)) return r.within(fmt::format("inputs[{}]", i));
  if (!read_input(r, e.input)) return r.within(fmt::format("inputs[{}].input", i));
  return true;
}

}  // namespace

std::string encode_command_binary(const Command& c) {
  std::string out;
  out.reserve(16 + 48 * c.inputs.size());
  Writer w{out};
  w.u8(kCommandBinaryV1);
  w.varint(c.term);
  w.zigzag(c.time_ms);
  w.varint(c.inputs.size());
  for (const Envelope& e : c.inputs) {
    w.str(e.source);
    w.varint(e.incarnation);
    w.varint(e.seq);
    // As JSON: an empty note is none; note_rejects is written even without a note (refused).
    const std::uint8_t flags = static_cast<std::uint8_t>((e.note.empty() ? 0 : kFlagNote) | (e.note_rejects ? kFlagNoteRejects : 0));
    w.u8(flags);
    if (!e.note.empty()) w.str(e.note);
    write_input(w, e.input);
  }
  return out;
}

Result<Command> decode_command_binary(std::string_view bytes) {
  if (bytes.size() > kMaxCommandBytes) {
    return fail(ErrorCode::kTooLarge, "command: {} bytes, more than {}", bytes.size(), kMaxCommandBytes);
  }
  Reader r{bytes};
  std::uint8_t format = 0;
  if (!r.u8(format, "format")) return fail(ErrorCode::kInvalidInput, "command: empty");
  if (format != kCommandBinaryV1) {
    return fail(ErrorCode::kInvalidInput, "command: format byte {:#04x} is not binary version 1 ({:#04x})", format,
                kCommandBinaryV1);
  }
  Command c;
  std::uint64_t n = 0;
  if (!r.varint(c.term, "'term'") || !r.zigzag(c.time_ms, "'time_ms'") || !r.varint(n, "'inputs'")) {
    r.within("command");
    return std::unexpected(r.take_error());
  }
  if (n > kMaxInputsPerCommand) {
    return fail(ErrorCode::kTooLarge, "command: {} inputs, more than {}", n, kMaxInputsPerCommand);
  }
  // An envelope takes at least 6 bytes (source, incarnation, seq, flags, kind, one field).
  if (n > r.left() / 6) {
    return fail(ErrorCode::kInvalidInput, "command: {} inputs do not fit in the {} bytes left", n, r.left());
  }
  c.inputs.resize(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < c.inputs.size(); ++i) {
    if (!read_envelope(r, c.inputs[i], i)) return std::unexpected(r.take_error());
  }
  if (r.left() != 0) return fail(ErrorCode::kInvalidInput, "command: {} bytes after the last input", r.left());
  return c;
}

}  // namespace cadre::reorg
