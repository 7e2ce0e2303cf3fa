// Private to cadre::reorg_config: the one seam between yaml-cpp and cadre's typed config structs.
//
// Every yaml-cpp call of the loaders goes through here. A Reader collects errors as
// "FILE:LINE:COL: error: WHAT, expected EXPECTED" lines (1-based), counts every node it visits
// against a budget (so aliases that fan out cannot make a small file expensive) and never lets a
// yaml-cpp exception out. Readers return std::optional: empty means "an error was recorded here".
// Thread-safety: one Reader per parse.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "cadre/common/error.hpp"
#include "cadre/reorg/goal_model.hpp"
#include "cadre/reorg/ids.hpp"
#include "cadre/reorg/organization.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::reorg::config::detail {

inline constexpr std::size_t kMaxFileBytes = std::size_t{4} << 20;   // 4 MiB
inline constexpr std::size_t kMaxNodeVisits = std::size_t{1} << 21;  // aliases counted each time
inline constexpr std::size_t kMaxReportedErrors = 20;
inline constexpr std::size_t kMaxIdLength = 64;

// A YAML node with the place to blame for it. yaml-cpp gives an empty value (`key:`) the mark of
// whatever follows it, so for those `mark` is the key's.
struct Val {
  YAML::Node node;
  YAML::Mark mark;
};

struct Key {
  std::string name;
  YAML::Mark mark;
};

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] SourceLocation where(const YAML::Mark& m) const;

  // Records "FILE:L:C: error: WHAT, expected EXPECTED".
  void error(const YAML::Mark& at, std::string_view what, std::string_view expected);
  // A line that already has its location (validate()'s diagnostics).
  void error_line(const std::string& line);
  // An error that makes the whole parse kTooLarge (file size, node budget).
  void too_large(const YAML::Mark& at, std::string_view what, std::string_view expected);
  // Counts one visited node; false (and one kTooLarge error) once the budget is spent.
  [[nodiscard]] bool visit(const YAML::Mark& at);

  [[nodiscard]] bool ok() const { return errors_ == 0; }
  // False once kMaxReportedErrors lines are kept: callers may skip building costly messages.
  [[nodiscard]] bool reporting() const { return lines_.size() < kMaxReportedErrors; }
  // Counts an error whose message would not be shown anyway.
  void count_error() { ++errors_; }
  [[nodiscard]] bool is_too_large() const { return too_large_; }
  // The collected errors as one Error (kTooLarge if a limit was hit, else kInvalidInput).
  [[nodiscard]] Error take_error() const;

 private:
  std::string file_;
  std::vector<std::string> lines_;
  std::size_t errors_ = 0;
  std::size_t visits_ = 0;
  bool too_large_ = false;
};

// Size check, then yaml-cpp, with its exceptions turned into located errors. Exactly one
// document whose top level is a map; otherwise an error and nullopt.
[[nodiscard]] std::optional<Val> load_document(Reader& r, std::string_view text, std::string_view top_key);

// A map node's entries in file order. open() reports non-scalar and duplicate keys;
// check_keys() reports unknown keys, naming the allowed ones. The map stays usable after either.
class MapView {
 public:
  // `what` names the map in messages ("goal class 'MonitorArea'"). A null node is an empty map.
  // nullopt when `v` is not a map.
  [[nodiscard]] static std::optional<MapView> open(Reader& r, const Val& v, std::string_view what);
  void check_keys(Reader& r, std::span<const std::string_view> allowed) const;
  void set_what(std::string what) { what_ = std::move(what); }

  [[nodiscard]] std::optional<Val> get(std::string_view key) const;
  [[nodiscard]] bool has(std::string_view key) const { return find(key) != nullptr; }
  [[nodiscard]] const Key* key(std::string_view key) const;
  // As get(); records "missing key 'KEY' in WHAT, expected EXPECTED" when absent.
  [[nodiscard]] std::optional<Val> require(Reader& r, std::string_view key, std::string_view expected) const;
  [[nodiscard]] const std::vector<std::pair<Key, Val>>& entries() const { return entries_; }
  [[nodiscard]] const YAML::Mark& mark() const { return mark_; }
  [[nodiscard]] const std::string& what() const { return what_; }

 private:
  [[nodiscard]] const std::pair<Key, Val>* find(std::string_view key) const;
  std::vector<std::pair<Key, Val>> entries_;
  std::map<std::string, std::size_t, std::less<>> index_;
  YAML::Mark mark_;
  std::string what_;
};

// A sequence node's items. A null node is an empty list. nullopt when `v` is not a list.
[[nodiscard]] std::optional<std::vector<Val>> open_list(Reader& r, const Val& v, std::string_view what,
                                                        std::string_view expected);

// Scalars. `what` is a noun phrase for the message ("achieves value of 'PatrolArea'").
[[nodiscard]] std::optional<std::string> read_string(Reader& r, const Val& v, std::string_view what);
// An identifier: [A-Za-z0-9_] then [A-Za-z0-9_.-], at most kMaxIdLength characters.
[[nodiscard]] std::optional<std::string> read_id(Reader& r, const Val& v, std::string_view what);
[[nodiscard]] std::optional<bool> read_bool(Reader& r, const Val& v, std::string_view what);
[[nodiscard]] std::optional<std::int64_t> read_int(Reader& r, const Val& v, std::string_view what);
[[nodiscard]] std::optional<double> read_real(Reader& r, const Val& v, std::string_view what);
// A real number in [0, 1] (achieves, possesses, thresholds).
[[nodiscard]] std::optional<double> read_unit(Reader& r, const Val& v, std::string_view what);
// One of `choices`; an unknown word gets the closest choice suggested.
[[nodiscard]] std::optional<std::string> read_choice(Reader& r, const Val& v, std::string_view what,
                                                     std::span<const std::string_view> choices);
// A parameter value of the declared type (point: [x, y]; polygon: at least 3 points).
[[nodiscard]] std::optional<Value> read_value(Reader& r, const Val& v, ParamType type, std::string_view what);
[[nodiscard]] std::string describe_type(ParamType type);

// The known names of one kind, for "unknown X" errors with a suggestion.
class NameTable {
 public:
  explicit NameTable(std::string kind) : kind_(std::move(kind)) {}
  // False (and a "duplicate" error naming the first declaration) when `name` is already known.
  bool declare(Reader& r, const std::string& name, const YAML::Mark& at);
  // For names that are already known to be unique (a loaded organization's).
  void add(const std::string& name) { names_.emplace(name, YAML::Mark::null_mark()); }
  [[nodiscard]] bool contains(std::string_view name) const { return names_.contains(name); }
  // False (and "unknown KIND 'name', expected one of ...; did you mean ...?") when unknown.
  bool check(Reader& r, const std::string& name, const YAML::Mark& at) const;
  [[nodiscard]] const std::string& kind() const { return kind_; }

 private:
  std::string kind_;
  std::map<std::string, YAML::Mark, std::less<>> names_;
};

// One list entry `{id: NAME, ...}` of kind `kind` ("role"): the map (named "role 'NAME'" in later
// messages), its id (declared in `table` when given; empty when missing or malformed) and its
// unknown keys checked against `keys`. nullopt when the entry is not a map.
struct IdItem {
  MapView map;
  std::string id;
  YAML::Mark id_mark;
};
[[nodiscard]] std::optional<IdItem> open_id_item(Reader& r, const Val& v, std::string_view kind,
                                                 std::span<const std::string_view> keys, NameTable* table);

// The names a loaded organization declares, for team and scenario files.
struct OrgNames {
  explicit OrgNames(const Organization& org);
  NameTable caps{"capability"};
  NameTable events{"event class"};
  NameTable goals{"goal class"};
  NameTable roles{"role"};
  NameTable types{"agent type"};
};

// A team member `{id, types, possesses}`: possesses = org.type_possesses(types), then the
// overrides. The id is declared in `agents`.
[[nodiscard]] std::optional<Agent> read_agent(Reader& r, const Val& v, const Organization& org,
                                              const OrgNames& names, NameTable& agents);

// "'X' (did you mean?)" helpers, exposed for tests of the wording.
[[nodiscard]] std::optional<std::string> closest(std::string_view word,
                                                 std::span<const std::string> candidates);
[[nodiscard]] std::string expected_one_of(std::span<const std::string> candidates, std::string_view word);

// True for a valid identifier (see read_id).
[[nodiscard]] bool is_id(std::string_view s);
[[nodiscard]] std::string id_expectation();
// 'text', shortened to 60 characters and with control characters escaped.
[[nodiscard]] std::string quote(std::string_view s);

// Parameter values for `specs` from a map `name: value`. Unknown names are errors; with
// `require_all` so are missing ones (reported at `v.mark`).
[[nodiscard]] std::optional<Params> read_params(Reader& r, const Val& v, const std::vector<ParamSpec>& specs,
                                                std::string_view owner, bool require_all);

// The text of a file for the parse functions: kIo when it cannot be read, kTooLarge beyond 4 MiB.
[[nodiscard]] Result<std::string> read_text_file(const std::string& path);

// The value as a message shows it: 'text' (shortened), a map, a list, an empty value.
[[nodiscard]] std::string describe(const YAML::Node& n);

}  // namespace cadre::reorg::config::detail
