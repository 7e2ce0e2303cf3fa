// The Raft log's command codec (command_codec.hpp): the binary format round-trips every
// Command exactly over random commands (every Input alternative, every Value type, edge values);
// it accepts exactly the commands the JSON format accepts (random commands with one bad field
// each: both refuse, or both give the same command); truncated, extended and garbage bytes are
// Errors, never a crash; the encoding is canonical; and a JSON command written by the previous
// encoder (test/unit/golden/command_json_v0.json) still decodes, and replays to the same state
// as its binary encoding; the binary bytes of that command are fixed (command_binary_v1.bin).
// CADRE_WRITE_FIXTURE=1 writes the fixtures again (only for a deliberate new format version).
#include "cadre/reorg/command_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <type_traits>
#include <variant>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg {
namespace {

using ::testing::HasSubstr;

// --- equality of commands (Input has no operator==) --------------------------------------------

bool same_agent(const Agent& a, const Agent& b) { return a.id == b.id && a.types == b.types && a.possesses == b.possesses; }

bool same_input(const Input& a, const Input& b) {
  if (a.index() != b.index()) return false;
  return std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        const T& y = std::get<T>(b);
        if constexpr (std::is_same_v<T, AppEvent>) {
          return x.cls == y.cls && x.params == y.params && x.pursued == y.pursued;
        } else if constexpr (std::is_same_v<T, GoalAchieved> || std::is_same_v<T, GoalFailed> || std::is_same_v<T, UnpinGoal>) {
          return x.goal == y.goal;
        } else if constexpr (std::is_same_v<T, AgentJoined>) {
          return same_agent(x.agent, y.agent);
        } else if constexpr (std::is_same_v<T, AgentLost> || std::is_same_v<T, Decommission> || std::is_same_v<T, Readmit>) {
          return x.agent == y.agent;
        } else if constexpr (std::is_same_v<T, PossessesChanged>) {
          return x.agent == y.agent && x.capability == y.capability &&
                 std::bit_cast<std::uint64_t>(x.value) == std::bit_cast<std::uint64_t>(y.value);
        } else if constexpr (std::is_same_v<T, PinGoal>) {
          return x.goal == y.goal && x.agent == y.agent;
        } else if constexpr (std::is_same_v<T, ForbidRole> || std::is_same_v<T, AllowRole>) {
          return x.role == y.role && x.agent == y.agent;
        } else {
          static_assert(std::is_same_v<T, Reorganize>);
          return x.mode == y.mode;
        }
      },
      a);
}

bool same_command(const Command& a, const Command& b) {
  if (a.term != b.term || a.time_ms != b.time_ms || a.inputs.size() != b.inputs.size()) return false;
  for (std::size_t i = 0; i < a.inputs.size(); ++i) {
    const Envelope &x = a.inputs[i], &y = b.inputs[i];
    if (x.source != y.source || x.seq != y.seq || x.incarnation != y.incarnation || x.note != y.note ||
        x.note_rejects != y.note_rejects || !same_input(x.input, y.input)) {
      return false;
    }
  }
  return true;
}

// For failure messages: the JSON text shows every field.
std::string show(const Command& c) { return encode_command_json(c).substr(0, 2000); }

// --- random commands ---------------------------------------------------------------------------

class Gen {
 public:
  explicit Gen(std::uint64_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  bool chance(double p) { return std::bernoulli_distribution(p)(rng_); }

  std::uint64_t u64() {
    static constexpr std::uint64_t kEdges[] = {0, 1, 127, 128, 16383, 16384, (1ULL << 32) - 1, 1ULL << 63,
                                               std::numeric_limits<std::uint64_t>::max() - 1,
                                               std::numeric_limits<std::uint64_t>::max()};
    if (chance(0.4)) return kEdges[below(std::size(kEdges))];
    return std::uniform_int_distribution<std::uint64_t>()(rng_) >> below(64);
  }
  std::int64_t i64() {
    static constexpr std::int64_t kEdges[] = {0, -1, 1, -64, 63, 64, -65, 1'797'000'000'000,
                                              std::numeric_limits<std::int64_t>::min(),
                                              std::numeric_limits<std::int64_t>::max()};
    if (chance(0.4)) return kEdges[below(std::size(kEdges))];
    return std::uniform_int_distribution<std::int64_t>()(rng_) >> below(64);
  }
  // Finite: the JSON codec's policy (a non-finite real makes the command undecodable) is
  // tested in the mutations.
  double real() {
    static constexpr double kEdges[] = {0.0, -0.0, 1.0, -1.0, 0.1, 1e-300, 4.9e-324, -2.2250738585072014e-308,
                                        std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
                                        1797000000000.25};
    if (chance(0.3)) return kEdges[below(std::size(kEdges))];
    return std::uniform_real_distribution<double>(-1e6, 1e6)(rng_);
  }
  double level() {
    if (chance(0.3)) return chance(0.5) ? 0.0 : 1.0;
    return std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  }
  // Valid UTF-8, any bytes JSON can carry (NUL and control characters too), often empty.
  std::string text(std::size_t max_len = 24) {
    static const std::vector<std::string> kPieces{"a", "Z", "/", " ", "-", "_", "\"", "\\", "{", "[", std::string(1, '\0'),
                                                  "\n", "\x7f", "\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\xa4\x96",
                                                  "\xed\x9f\xbf", "\xf4\x8f\xbf\xbf"};
    std::string s;
    const std::size_t n = below(max_len + 1);
    for (std::size_t i = 0; i < n; ++i) s += kPieces[below(kPieces.size())];
    return s;
  }
  std::string source() {
    if (chance(0.1)) return std::string(kMaxSourceLength, 's');
    std::string s = chance(0.5) ? "bridge/" : "reorgd/r";
    const std::size_t n = below(20);
    for (std::size_t i = 0; i < n; ++i) s += chance(0.9) ? std::string(1, static_cast<char>('a' + below(26))) : "\xc3\xa9";
    return s;
  }
  Point point() { return {real(), real()}; }
  Value value() {
    switch (below(6)) {
      case 0: return Value{chance(0.5)};
      case 1: return Value{i64()};
      case 2: return Value{real()};
      case 3: return Value{text()};
      case 4: return Value{point()};
      default: {
        Polygon p(below(chance(0.1) ? 200 : 8));
        for (Point& q : p) q = point();
        return Value{p};
      }
    }
  }
  Params params() {
    Params p;
    const std::size_t n = below(6);
    for (std::size_t i = 0; i < n; ++i) p.insert_or_assign(text(8), value());
    return p;
  }
  Agent agent() {
    Agent a;
    a.id = AgentId{text()};
    const std::size_t types = below(4);
    for (std::size_t i = 0; i < types; ++i) a.types.emplace_back(text(8));
    const std::size_t caps = below(5);
    for (std::size_t i = 0; i < caps; ++i) a.possesses.insert_or_assign(CapabilityId{text(8)}, level());
    return a;
  }
  Input input(std::size_t kind) {
    switch (kind) {
      case 0: return AppEvent{EventClassId{text()}, params(), GoalId{u64()}};
      case 1: return GoalAchieved{GoalId{u64()}};
      case 2: return GoalFailed{GoalId{u64()}};
      case 3: return AgentJoined{agent()};
      case 4: return AgentLost{AgentId{text()}};
      case 5: return PossessesChanged{AgentId{text()}, CapabilityId{text()}, real()};
      case 6: return Decommission{AgentId{text()}};
      case 7: return Readmit{AgentId{text()}};
      case 8: return PinGoal{GoalId{u64()}, AgentId{text()}};
      case 9: return UnpinGoal{GoalId{u64()}};
      case 10: return ForbidRole{RoleId{text()}, AgentId{text()}};
      case 11: return AllowRole{RoleId{text()}, AgentId{text()}};
      default: return Reorganize{chance(0.5) ? ReorgMode::kPartial : ReorgMode::kFull};
    }
  }
  Envelope envelope() {
    Envelope e;
    e.source = source();
    e.incarnation = u64();
    e.seq = std::max<std::uint64_t>(1, u64());
    e.input = input(below(std::variant_size_v<Input>));
    if (chance(0.1)) {
      e.note = chance(0.2) ? std::string(kMaxNoteBytes, 'n') : "replica r4: add done";
      e.note_rejects = chance(0.5);
    }
    return e;
  }
  Command command() {
    Command c{u64(), i64(), {}};
    const std::size_t n = below(chance(0.05) ? 300 : 9);
    for (std::size_t i = 0; i < n; ++i) c.inputs.push_back(envelope());
    return c;
  }

 private:
  std::mt19937_64 rng_;
};

constexpr std::uint64_t kSeeds = 3000;

// --- round trip --------------------------------------------------------------------------------

TEST(CommandCodec, RandomCommandsSurviveTheBinaryFormatExactly) {
  std::size_t inputs = 0;
  std::set<std::size_t> kinds;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    Gen g{seed};
    const Command c = g.command();
    inputs += c.inputs.size();
    for (const auto& e : c.inputs) kinds.insert(e.input.index());
    const std::string bytes = encode_command(c);
    ASSERT_EQ(static_cast<unsigned char>(bytes.at(0)), kCommandBinaryV1);
    auto back = decode_command(bytes);
    ASSERT_TRUE(back) << "seed " << seed << ": " << back.error().message << "\n" << show(c);
    ASSERT_TRUE(same_command(*back, c)) << "seed " << seed << "\n" << show(c) << "\n" << show(*back);
    EXPECT_EQ(encode_command(*back), bytes) << "seed " << seed;  // canonical
    // The JSON format gives the same command (it has the same policy).
    auto json = decode_command(encode_command_json(c));
    ASSERT_TRUE(json) << "seed " << seed << ": " << json.error().message;
    ASSERT_TRUE(same_command(*json, c)) << "seed " << seed;
    EXPECT_LT(bytes.size(), encode_command_json(c).size()) << "seed " << seed;
  }
  EXPECT_EQ(kinds.size(), std::variant_size_v<Input>);
  EXPECT_GT(inputs, kSeeds);
}

TEST(CommandCodec, EdgeValuesSurvive) {
  Command c{std::numeric_limits<std::uint64_t>::max(), std::numeric_limits<std::int64_t>::min(), {}};
  Params p{{"", Value{std::string{}}},
           {"b", Value{false}},
           {"i", Value{std::numeric_limits<std::int64_t>::min()}},
           {"j", Value{std::numeric_limits<std::int64_t>::max()}},
           {"nz", Value{-0.0}},
           {"p", Value{Polygon{}}},
           {"tiny", Value{4.9e-324}}};
  c.inputs.push_back(Envelope{std::string(kMaxSourceLength, 'x'), std::numeric_limits<std::uint64_t>::max(),
                              AppEvent{EventClassId{""}, p, GoalId{std::numeric_limits<std::uint64_t>::max()}},
                              std::numeric_limits<std::uint64_t>::max(), std::string(kMaxNoteBytes, 'n'), true});
  c.inputs.push_back(Envelope{"s", 1, AgentJoined{Agent{AgentId{""}, {}, {}, {}}}, 0});
  auto back = decode_command(encode_command(c));
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_TRUE(same_command(*back, c)) << show(*back);
  const auto& e = std::get<AppEvent>(back->inputs[0].input);
  EXPECT_TRUE(std::signbit(std::get<double>(e.params.at("nz"))));  // -0.0 stays -0.0
}

// --- the same accepted set as JSON --------------------------------------------------------------

// One bad field in a valid command (or one that JSON's encoding changes): a NaN or an infinity
// anywhere a real goes, a level outside [0, 1], a bad source or seq or note, bytes that are not
// UTF-8 in any string (JSON writes U+FFFD for them; two names can then become one).
void mutate(Gen& g, Command& c) {
  const double bad_reals[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                              -std::numeric_limits<double>::infinity()};
  const double bad = bad_reals[g.below(3)];
  const std::string not_utf8[] = {"\xff", "a\xc3", "\xed\xa0\x80", "\xc0\xaf", "\xf4\x90\x80\x80", "x\x80y"};
  const std::string bytes = not_utf8[g.below(std::size(not_utf8))];
  if (c.inputs.empty()) c.inputs.push_back(g.envelope());
  Envelope& e = c.inputs[g.below(c.inputs.size())];
  switch (g.below(12)) {
    case 0: e.input = AppEvent{EventClassId{"patrol"}, {{"area", Value{Polygon{{0, 0}, {bad, 1}}}}}, GoalId{4}}; break;
    case 1: e.input = AppEvent{EventClassId{"patrol"}, {{"x", Value{bad}}}, GoalId{4}}; break;
    case 2: e.input = AppEvent{EventClassId{"patrol"}, {{"at", Value{Point{1, bad}}}}, GoalId{4}}; break;
    case 3: e.input = PossessesChanged{AgentId{"p1"}, CapabilityId{"c"}, bad}; break;
    case 4: {
      Agent a{AgentId{"p1"}, {}, {{CapabilityId{"c"}, g.chance(0.5) ? bad : (g.chance(0.5) ? 1.5 : -0.25)}}, {}};
      e.input = AgentJoined{a};
      break;
    }
    case 5: e.source = g.chance(0.3) ? "" : (g.chance(0.5) ? "a\x01" + e.source : std::string(kMaxSourceLength + 1, 's')); break;
    case 6: e.source = "bridge/" + bytes; break;  // U+FFFD: valid, unless it makes the source too long
    case 7: e.seq = 0; break;
    case 8: e.note = g.chance(0.5) ? std::string(kMaxNoteBytes + 1, 'n') : std::string{}; e.note_rejects = true; break;
    case 9: e.input = AppEvent{EventClassId{bytes}, {{bytes, Value{bytes}}, {"\xfe", Value{std::int64_t{2}}}}, GoalId{1}}; break;
    case 10: {
      Agent a{AgentId{bytes}, {AgentTypeId{bytes}}, {{CapabilityId{bytes}, 0.5}, {CapabilityId{"\xfe"}, 0.25}}, {}};
      e.input = AgentJoined{a};
      break;
    }
    default: e.source = std::string(kMaxSourceLength - 2, 's') + bytes; break;
  }
}

TEST(CommandCodec, TheBinaryFormatAcceptsExactlyWhatJsonAccepts) {
  std::size_t refused = 0, accepted = 0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    Gen g{seed};
    Command c = g.command();
    mutate(g, c);
    auto json = decode_command(encode_command_json(c));
    auto binary = decode_command(encode_command(c));
    ASSERT_EQ(binary.has_value(), json.has_value())
        << "seed " << seed << ": " << (json ? binary.error().message : json.error().message) << "\n" << show(c);
    if (binary) {
      ++accepted;
      ASSERT_TRUE(same_command(*binary, *json)) << "seed " << seed << "\n" << show(*binary) << "\n" << show(*json);
    } else {
      ++refused;
      EXPECT_EQ(binary.error().code, json.error().code) << "seed " << seed << ": " << binary.error().message;
    }
  }
  EXPECT_GT(refused, kSeeds / 3);   // the mutations do refuse
  EXPECT_GT(accepted, kSeeds / 20);  // and some only change strings, as JSON does
}

TEST(CommandCodec, BadValuesNameWhereTheyAre) {
  struct Case {
    Envelope e;
    std::string says;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Case> cases{
      {{"s", 1, AppEvent{EventClassId{"patrol"}, {{"area", Value{Polygon{{0, 0}, {nan, 1}}}}}, GoalId{4}}, 1},
       "inputs[0].input: parameter 'area': a point must be finite"},
      {{"s", 1, AppEvent{EventClassId{"e"}, {{"x", Value{nan}}}, GoalId{4}}, 1}, "parameter 'x': a real value must be finite"},
      {{"s", 1, PossessesChanged{AgentId{"p"}, CapabilityId{"c"}, nan}, 1}, "inputs[0].input: 'value' must be finite"},
      {{"s", 1, AgentJoined{Agent{AgentId{"p"}, {}, {{CapabilityId{"c"}, 1.5}}, {}}}, 1},
       "inputs[0].input: 'agent': 'possesses.c' = 1.5 is outside [0, 1]"},
      {{"", 1, Reorganize{}, 1}, "inputs[0]: 'source' must have 1 to 256 bytes and no control characters (0 bytes)"},
      {{"a\tb", 1, Reorganize{}, 1}, "'source' must have 1 to 256 bytes"},
      {{"s", 0, Reorganize{}, 1}, "inputs[0]: 'seq' starts at 1"},
      {{"s", 1, Reorganize{}, 1, std::string(kMaxNoteBytes + 1, 'n')}, "'note' must be a string of 1 to 1024 bytes"},
      {{"s", 1, Reorganize{}, 1, "", true}, "'note_rejects' must be a boolean, with a 'note'"},
  };
  for (const auto& c : cases) {
    auto r = decode_command(encode_command(Command{1, 0, {c.e}}));
    ASSERT_FALSE(r) << c.says;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
    EXPECT_THAT(r.error().message, HasSubstr(c.says));
    EXPECT_FALSE(decode_command(encode_command_json(Command{1, 0, {c.e}}))) << c.says;  // as in JSON
  }
}

// --- bytes that are not a command ----------------------------------------------------------------

std::string bin(std::initializer_list<int> bytes) {
  std::string s;
  for (int b : bytes) s.push_back(static_cast<char>(b));
  return s;
}

TEST(CommandCodec, EveryTruncationAndEveryExtraByteIsAnError) {
  Gen g{42};
  std::size_t checked = 0;
  for (int i = 0; i < 40; ++i) {
    const std::string bytes = encode_command(g.command());
    // Every prefix of a short command; of a long one (quadratic) about 500, and its last 64.
    const std::size_t step = std::max<std::size_t>(1, bytes.size() / 500);
    for (std::size_t n = 0; n < bytes.size(); n += (n + 64 >= bytes.size() ? 1 : step)) {
      auto r = decode_command_binary(std::string_view{bytes}.substr(0, n));
      ASSERT_FALSE(r) << "prefix of " << n << " of " << bytes.size() << " bytes decoded";
      EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
      ++checked;
    }
    auto longer = decode_command(bytes + std::string(1, '\0'));
    ASSERT_FALSE(longer);
    EXPECT_THAT(longer.error().message, HasSubstr("1 bytes after the last input"));
  }
  EXPECT_GT(checked, 1000u);  // about 6,000
  EXPECT_THAT(decode_command_binary(bin({0xB1, 1, 2})).error().message, HasSubstr("command: 'inputs': the bytes end at 3"));
}

TEST(CommandCodec, MalformedBinaryCommandsGiveClearErrors) {
  // term 1, time 0, one input from "s" (incarnation 1, seq 1, no flags) of the given kind and body.
  auto one = [](std::initializer_list<int> input) {
    std::string s = bin({0xB1, 1, 0, 1, 1, 's', 1, 1, 0});
    return s + bin(input);
  };
  struct Case {
    std::string bytes;
    std::string says;
  };
  const std::vector<Case> cases{
      {bin({0xB0}), "format byte 0xb0 is a binary version this replica does not know"},
      {bin({0xBF, 0}), "format byte 0xbf"},
      {bin({0xB1, 0x81, 0x00, 0, 0}), "command: 'term': the number is not in its shortest form"},
      {bin({0xB1, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02, 0, 0}), "'term': the number does not fit 64 bits"},
      {bin({0xB1, 1, 0, 0xff, 0xff, 0xff, 0xff, 0x0f}), "command: 4294967295 inputs, more than 65536"},
      {bin({0xB1, 1, 0, 0x80, 0x80, 0x04}), "command: 65536 inputs do not fit in the 0 bytes left"},
      {one({13}), "inputs[0].input: unknown input kind 13"},
      {one({12, 2}), "inputs[0].input: mode must be partial or full"},
      {one({0, 1, 'e', 1, 1, 'x', 6, 1}), "parameter 'x': unknown value type 6"},
      {one({0, 1, 'e', 1, 1, 'x', 0, 2, 1}), "parameter 'x': a bool value is 0 or 1, not 2"},
      {one({0, 1, 'e', 2, 1, 'y', 0, 1, 1, 'x', 0, 1, 1}), "parameter 'x' does not follow 'y'"},
      {one({0, 1, 'e', 2, 1, 'x', 0, 1, 1, 'x', 0, 1, 1}), "parameter 'x' does not follow 'x'"},
      {one({0, 1, 'e', 1, 1, 'x', 5, 0xff, 0x7f}), "a polygon's points: the bytes end"},  // no 16,383 points here
      {one({0, 1, 'e', 0, 0x81}), "'goal': the bytes end"},
      {one({4, 2, 0xc3, 'x'}), "inputs[0].input: 'agent': not UTF-8"},
      {one({4, 0x7f, 'a'}), "'agent': the bytes end"},
      {one({3, 0, 0, 2, 1, 'b', 0, 0, 0, 0, 0, 0, 0, 0, 1, 'a', 0, 0, 0, 0, 0, 0, 0, 0}),
       "'possesses.a' does not follow 'b'"},
      {bin({0xB1, 1, 0, 1, 1, 's', 1, 1, 4, 12, 0}), "inputs[0]: unknown flags 0x4"},
      {bin({0xB1, 1, 0, 1, 1, 's', 1, 1, 2, 12, 0}), "inputs[0]: 'note_rejects' must be a boolean, with a 'note'"},
      {bin({0xB1, 1, 0, 1, 1, 's', 1, 1, 1, 0, 12, 0}), "inputs[0]: 'note' must be a string of 1 to 1024 bytes"},
      {bin({0xB1, 1, 0, 1, 1, 0x7f, 1, 1, 0, 12, 0}), "inputs[0]: 'source' must have 1 to 256 bytes"},
  };
  for (const auto& c : cases) {
    auto r = decode_command(c.bytes);
    ASSERT_FALSE(r) << c.says;
    EXPECT_THAT(r.error().message, HasSubstr(c.says));
  }
  // The good one each of them spoils.
  auto good = decode_command(one({12, 0}));
  ASSERT_TRUE(good) << good.error().message;
  EXPECT_EQ(std::get<Reorganize>(good->inputs.at(0).input).mode, ReorgMode::kPartial);
  // Beyond kMaxCommandBytes before anything is read.
  std::string huge = bin({0xB1});
  huge.resize(kMaxCommandBytes + 1);
  EXPECT_EQ(decode_command(huge).error().code, ErrorCode::kTooLarge);
}

// Random bytes and one-byte changes of valid commands: never a crash; whatever decodes is
// canonical (re-encodes to the same bytes). The fuzz target (test/fuzz/command_fuzz.cpp) checks
// the same over coverage-guided inputs; this is its bounded run in every CI pass (with ASan and
// UBSan in the sanitizer pass).
TEST(CommandCodec, GarbageAndFlippedBytesAreErrorsOrCanonical) {
  std::mt19937_64 rng{7};
  std::size_t accepted = 0;
  auto check = [&](const std::string& bytes) {
    auto r = decode_command_binary(bytes);
    if (!r) {
      EXPECT_FALSE(r.error().message.empty());
      return;
    }
    ++accepted;
    ASSERT_EQ(encode_command_binary(*r), bytes);
  };
  for (int i = 0; i < 20000; ++i) {
    std::string s(std::uniform_int_distribution<std::size_t>(0, 64)(rng), '\0');
    for (char& ch : s) ch = static_cast<char>(rng());
    if (!s.empty() && i % 2 == 0) s[0] = static_cast<char>(kCommandBinaryV1);
    check(s);
  }
  Gen g{99};
  for (int i = 0; i < 300; ++i) {
    const std::string bytes = encode_command(g.command());
    for (int k = 0; k < 30; ++k) {
      std::string s = bytes;
      s[1 + std::uniform_int_distribution<std::size_t>(0, s.size() - 2)(rng)] ^=
          static_cast<char>(1u << std::uniform_int_distribution<unsigned>(0, 7)(rng));
      check(s);
    }
  }
  EXPECT_GT(accepted, 100u);  // flipped bits in a name or a number still decode
}

// --- old journals ------------------------------------------------------------------------------

std::string read(const std::string& path) {
  std::ifstream in{path, std::ios::binary};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// What the fixture holds: every input kind, a note, a rejecting note.
Command fixture_command() {
  Command c{3, 1'797'000'000'000, {}};
  auto add = [&](std::string source, std::uint64_t seq, Input in) {
    c.inputs.push_back(Envelope{std::move(source), seq, std::move(in), 1'797'000'000'123});
  };
  const Polygon square{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  add("bridge/laptop", 1, AppEvent{EventClassId{"monitor"}, {{"area", Value{square}}}, GoalId{2}});
  add("bridge/laptop", 2,
      AppEvent{EventClassId{"patrol"},
               {{"area", Value{Polygon{{0, 0}, {1, 0}, {1, 1}, {0, 1}}}},
                {"area_id", Value{std::string{"A"}}},
                {"at", Value{Point{0.5, -2.25}}},
                {"n", Value{std::int64_t{-7}}},
                {"ok", Value{true}},
                {"w", Value{0.1}}},
               GoalId{4}});
  add("bridge/p1", 1, GoalAchieved{GoalId{5}});
  add("bridge/p1", 2, GoalFailed{GoalId{6}});
  add("reorgd/r1", 1,
      AgentJoined{Agent{AgentId{"p9"}, {AgentTypeId{"Patroller"}}, {{CapabilityId{"Movement"}, 1.0}, {CapabilityId{"Sensor"}, 0.5}}, {}}});
  add("reorgd/r1", 2, AgentLost{AgentId{"p2"}});
  add("reorgd/r1", 3, PossessesChanged{AgentId{"p1"}, CapabilityId{"Sensor"}, 0.25});
  add("console/op", 1, Decommission{AgentId{"p3"}});
  add("console/op", 2, Readmit{AgentId{"p3"}});
  add("console/op", 3, PinGoal{GoalId{7}, AgentId{"p1"}});
  add("console/op", 4, UnpinGoal{GoalId{7}});
  add("console/op", 5, ForbidRole{RoleId{"Patroller"}, AgentId{"p1"}});
  add("console/op", 6, AllowRole{RoleId{"Patroller"}, AgentId{"p1"}});
  add("console/op", 7, Reorganize{ReorgMode::kPartial});
  add("console/op", 8, Reorganize{ReorgMode::kFull});
  c.inputs.back().note = "replica r4: add done, members now r1:voter,r2:voter,r3:voter,r4:spare";
  add("console/op", 9, Reorganize{ReorgMode::kFull});
  c.inputs.back().note = "replica r9: promote failed: no such server";
  c.inputs.back().note_rejects = true;
  return c;
}

const std::string kFixture = std::string{CADRE_SOURCE_DIR} + "/test/unit/golden/command_json_v0.json";

TEST(CommandCodec, AJsonCommandOfAnOldJournalStillDecodes) {
  const Command want = fixture_command();
  if (std::getenv("CADRE_WRITE_FIXTURE") != nullptr) std::ofstream{kFixture, std::ios::binary} << encode_command_json(want);
  const std::string bytes = read(kFixture);
  ASSERT_FALSE(bytes.empty()) << kFixture;
  ASSERT_EQ(bytes.front(), '{');
  // The fixture is what the JSON encoder wrote (and still writes).
  EXPECT_EQ(bytes, encode_command_json(want));
  auto back = decode_command(bytes);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(same_command(*back, want)) << show(*back);
  // Its binary encoding gives the same command.
  auto binary = decode_command(encode_command(*back));
  ASSERT_TRUE(binary) << binary.error().message;
  EXPECT_TRUE(same_command(*binary, want));
}

// The binary format of the journals written from now on does not change by accident: the same
// command's bytes are those of test/unit/golden/command_binary_v1.bin (also the fuzz target's
// seed, test/fuzz/corpus/command/every-kind.bin).
TEST(CommandCodec, TheBinaryFormatIsFixed) {
  const std::string golden = std::string{CADRE_SOURCE_DIR} + "/test/unit/golden/command_binary_v1.bin";
  const std::string seed = std::string{CADRE_SOURCE_DIR} + "/test/fuzz/corpus/command/every-kind.bin";
  if (std::getenv("CADRE_WRITE_FIXTURE") != nullptr) {
    std::ofstream{golden, std::ios::binary} << encode_command(fixture_command());
    std::ofstream{seed, std::ios::binary} << encode_command(fixture_command());
  }
  const std::string bytes = read(golden);
  ASSERT_FALSE(bytes.empty()) << golden;
  EXPECT_EQ(encode_command(fixture_command()), bytes);
  EXPECT_EQ(read(seed), bytes);
  auto back = decode_command(bytes);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(same_command(*back, fixture_command()));
}

// A journal with JSON entries (written before) and binary ones (written after) replays to the
// same state as one written all in binary.
TEST(CommandCodec, AMixedJournalReplaysToTheSameState) {
  auto org = config::load_organization(std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml");
  ASSERT_TRUE(org) << org.error().message;
  auto team = config::load_team(std::string{CADRE_SOURCE_DIR} + "/config/teams/lab.yaml", *org);
  ASSERT_TRUE(team) << team.error().message;
  auto a = ReplicatedState::start(*org, team->agents);
  auto b = ReplicatedState::start(*org, team->agents);
  ASSERT_TRUE(a && b);
  std::vector<Command> log;
  log.push_back(fixture_command());
  const Polygon square{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  for (std::uint64_t i = 0; i < 20; ++i) {
    Params p{{"area", Value{Polygon{{0, 0}, {1, 0}, {1, 1}}}}, {"area_id", Value{"A" + std::to_string(i)}}};
    log.push_back(Command{3, 1'797'000'001'000 + static_cast<std::int64_t>(i),
                          {Envelope{"bridge/laptop", 3 + i, AppEvent{EventClassId{"patrol"}, p, GoalId{4}}, 1'797'000'000'123}}});
  }
  for (std::size_t i = 0; i < log.size(); ++i) {
    const std::string old = i < log.size() / 2 ? encode_command_json(log[i]) : encode_command(log[i]);
    auto ca = decode_command(old);
    auto cb = decode_command(encode_command(log[i]));
    ASSERT_TRUE(ca && cb);
    ASSERT_TRUE(a->apply(*ca, i + 1));
    ASSERT_TRUE(b->apply(*cb, i + 1));
  }
  EXPECT_GT(a->control().goals().instances().size(), 4u);  // the patrol events made goals
  EXPECT_EQ(digests(*a), digests(*b));
}

}  // namespace
}  // namespace cadre::reorg
