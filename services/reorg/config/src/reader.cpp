#include "reader.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include <fmt/format.h>

namespace cadre::reorg::config::detail {
namespace {

constexpr std::size_t kShownChars = 60;    // longer values are shortened in messages
constexpr std::size_t kShownChoices = 12;  // "one of: ..." lists at most this many names
constexpr std::size_t kMaxSuggestLength = 64;
constexpr std::size_t kMaxSuggestDistance = 2;

std::string shorten(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, std::min(s.size(), kShownChars))) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\x{:02x}", u);
    } else {
      out += c;
    }
  }
  if (s.size() > kShownChars) out += "...";
  return out;
}

bool is_plain(const YAML::Node& n) {
  return n.Tag() == "?";
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Optimal string alignment distance (Levenshtein plus adjacent transpositions).
std::size_t distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  std::vector<std::size_t> prev2(m + 1);
  std::vector<std::size_t> prev(m + 1);
  std::vector<std::size_t> cur(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
      }
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

bool is_id_char(char c, bool first) {
  const auto u = static_cast<unsigned char>(c);
  if (std::isalnum(u) != 0 || c == '_') return true;
  return !first && (c == '-' || c == '.');
}

// YAML 1.2 spellings of infinity and not-a-number, and the ones from_chars takes.
bool names_non_finite(std::string_view s) {
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  const std::string l = lower(s);
  return l == ".inf" || l == "inf" || l == "infinity" || l == ".nan" || l == "nan";
}

// The usual cause of yaml-cpp's terser messages, for people who do not write YAML every day.
std::string_view syntax_hint(std::string_view msg) {
  if (msg == YAML::ErrorMsg::MAP_VALUE) {
    return " (an unquoted value that contains ': ' starts a map there: put the value in quotes)";
  }
  if (msg == YAML::ErrorMsg::TAB_IN_INDENTATION) return " (indent with spaces, not tabs)";
  if (msg == YAML::ErrorMsg::END_OF_SEQ_FLOW) return " (a '[' without its ']')";
  if (msg == YAML::ErrorMsg::END_OF_MAP_FLOW) return " (a '{' without its '}')";
  if (msg == YAML::ErrorMsg::UNKNOWN_ANCHOR)
    return " (an alias '*name' needs an '&name' earlier in the file)";
  return "";
}

std::vector<std::string> to_strings(std::span<const std::string_view> words) {
  return {words.begin(), words.end()};
}

}  // namespace

std::string quote(std::string_view s) {
  return "'" + shorten(s) + "'";
}

bool is_id(std::string_view s) {
  if (s.empty() || s.size() > kMaxIdLength) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!is_id_char(s[i], i == 0)) return false;
  }
  return true;
}

std::string id_expectation() {
  return fmt::format("a name of letters, digits and '_' (then also '-' and '.'), at most {} characters",
                     kMaxIdLength);
}

// --- Reader ------------------------------------------------------------------------------------

SourceLocation Reader::where(const YAML::Mark& m) const {
  if (m.is_null() || m.line < 0 || m.column < 0) return SourceLocation{file_, 0, 0};
  return SourceLocation{file_, m.line + 1, m.column + 1};
}

void Reader::error(const YAML::Mark& at, std::string_view what, std::string_view expected) {
  const SourceLocation loc = where(at);
  if (loc.line > 0) {
    error_line(fmt::format("{}:{}:{}: error: {}, expected {}", file_, loc.line, loc.column, what, expected));
  } else {
    error_line(fmt::format("{}: error: {}, expected {}", file_, what, expected));
  }
}

void Reader::error_line(const std::string& line) {
  ++errors_;
  if (lines_.size() >= kMaxReportedErrors) return;
  // One problem, one line: yaml-cpp's messages can carry the offending raw character.
  std::string clean;
  clean.reserve(line.size());
  for (char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      clean += fmt::format("\\x{:02x}", u);
    } else {
      clean += c;
    }
  }
  lines_.push_back(std::move(clean));
}

void Reader::too_large(const YAML::Mark& at, std::string_view what, std::string_view expected) {
  too_large_ = true;
  error(at, what, expected);
}

bool Reader::visit(const YAML::Mark& at) {
  if (too_large_) return false;
  if (++visits_ <= kMaxNodeVisits) return true;
  too_large(
      at,
      fmt::format("the document expands to more than {} nodes (aliases counted each time they are used)",
                  kMaxNodeVisits),
      "a smaller file or fewer aliases");
  return false;
}

Error Reader::take_error() const {
  std::string message;
  for (const auto& line : lines_) {
    if (!message.empty()) message += '\n';
    message += line;
  }
  if (errors_ > lines_.size()) {
    message += fmt::format("\n{}: note: {} more errors not shown", file_, errors_ - lines_.size());
  }
  if (message.empty()) message = fmt::format("{}: error: invalid configuration", file_);
  return Error{too_large_ ? ErrorCode::kTooLarge : ErrorCode::kInvalidInput, std::move(message)};
}

// --- document ----------------------------------------------------------------------------------

std::optional<Val> load_document(Reader& r, std::string_view text, std::string_view top_key) {
  if (text.size() > kMaxFileBytes) {
    r.too_large(YAML::Mark::null_mark(), fmt::format("the file is {} bytes", text.size()),
                fmt::format("at most {} bytes (4 MiB)", kMaxFileBytes));
    return std::nullopt;
  }
  // yaml-cpp 0.7 loops forever in LoadAll on a token no node can start with (a ',' outside
  // [...] or {...}): each "document" stops before it without consuming it. So the documents are
  // first counted with the event parser, at most three, stopping when one starts where the
  // previous one did; then the first document is built with Load.
  struct DocumentStarts final : YAML::EventHandler {
    void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
    void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                         YAML::EmitterStyle::value) override {}
    void OnSequenceEnd() override {}
    void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                    YAML::EmitterStyle::value) override {}
    void OnMapEnd() override {}
    std::vector<YAML::Mark> starts;
  };
  const std::string owned(text);
  DocumentStarts docs;
  YAML::Node top;
  try {
    std::istringstream in(owned);
    YAML::Parser parser(in);
    while (docs.starts.size() < 3 && parser.HandleNextDocument(docs)) {
      const std::size_t n = docs.starts.size();
      if (n >= 2 && docs.starts[n - 1].pos == docs.starts[n - 2].pos) {
        const auto pos = static_cast<std::size_t>(std::max(docs.starts[n - 1].pos, 0));
        const std::string token = pos < owned.size() ? quote(owned.substr(pos, 1)) : std::string("the end");
        r.error(docs.starts[n - 1], fmt::format("YAML syntax error: {} cannot start a value here", token),
                owned.substr(pos, 1) == "," ? "well-formed YAML (a ',' belongs inside [...] or {...})"
                                            : "well-formed YAML");
        return std::nullopt;
      }
    }
    if (docs.starts.size() == 1) top = YAML::Load(owned);
  } catch (const YAML::Exception& e) {
    r.error(e.mark, fmt::format("YAML syntax error: {}", e.msg),
            fmt::format("well-formed YAML{}", syntax_hint(e.msg)));
    return std::nullopt;
  }
  const std::string expected_top = fmt::format("a map with the key '{}'", top_key);
  if (docs.starts.size() > 1) {
    r.error(docs.starts[1], "a second YAML document starts here", "one document per file");
    return std::nullopt;
  }
  if (docs.starts.empty() || top.IsNull()) {
    r.error(YAML::Mark::null_mark(), "the file is empty", expected_top);
    return std::nullopt;
  }
  YAML::Mark mark = top.Mark();
  if (mark.is_null()) mark = YAML::Mark{};
  if (!top.IsMap()) {
    r.error(mark, fmt::format("the top level is {}", describe(top)), expected_top);
    return std::nullopt;
  }
  return Val{top, mark};
}

// --- maps and lists ----------------------------------------------------------------------------

std::optional<MapView> MapView::open(Reader& r, const Val& v, std::string_view what) {
  if (!r.visit(v.mark)) return std::nullopt;
  MapView view;
  view.mark_ = v.mark;
  view.what_ = std::string(what);
  if (v.node.IsNull()) return view;
  if (!v.node.IsMap()) {
    r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), "a map");
    return std::nullopt;
  }
  for (auto it = v.node.begin(); it != v.node.end(); ++it) {
    const YAML::Node k = it->first;
    const YAML::Node value = it->second;
    YAML::Mark key_mark = k.Mark().is_null() ? v.mark : k.Mark();
    if (!r.visit(key_mark)) return std::nullopt;
    if (!k.IsScalar()) {
      r.error(key_mark, fmt::format("a key of {} is {}", what, describe(k)), "a plain name");
      continue;
    }
    Key key{k.Scalar(), key_mark};
    const YAML::Mark value_mark = value.IsNull() || value.Mark().is_null() ? key_mark : value.Mark();
    if (auto seen = view.index_.find(key.name); seen != view.index_.end()) {
      const SourceLocation first = r.where(view.entries_[seen->second].first.mark);
      r.error(key_mark,
              fmt::format("duplicate key {} in {} (first at line {}, column {})", quote(key.name), what,
                          first.line, first.column),
              "each key at most once");
      continue;
    }
    view.index_.emplace(key.name, view.entries_.size());
    view.entries_.emplace_back(std::move(key), Val{value, value_mark});
  }
  return view;
}

void MapView::check_keys(Reader& r, std::span<const std::string_view> allowed) const {
  for (const auto& [key, value] : entries_) {
    if (std::find(allowed.begin(), allowed.end(), key.name) != allowed.end()) continue;
    r.error(key.mark, fmt::format("unknown key {} in {}", quote(key.name), what_),
            expected_one_of(to_strings(allowed), key.name));
  }
}

const std::pair<Key, Val>* MapView::find(std::string_view key) const {
  auto it = index_.find(key);
  return it == index_.end() ? nullptr : &entries_[it->second];
}

std::optional<Val> MapView::get(std::string_view key) const {
  const auto* e = find(key);
  if (e == nullptr) return std::nullopt;
  return e->second;
}

const Key* MapView::key(std::string_view key) const {
  const auto* e = find(key);
  return e == nullptr ? nullptr : &e->first;
}

std::optional<Val> MapView::require(Reader& r, std::string_view key, std::string_view expected) const {
  auto v = get(key);
  if (!v) r.error(mark_, fmt::format("missing key '{}' in {}", key, what_), expected);
  return v;
}

std::optional<std::vector<Val>> open_list(Reader& r, const Val& v, std::string_view what,
                                          std::string_view expected) {
  if (!r.visit(v.mark)) return std::nullopt;
  std::vector<Val> items;
  if (v.node.IsNull()) return items;
  if (!v.node.IsSequence()) {
    r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), expected);
    return std::nullopt;
  }
  items.reserve(std::min<std::size_t>(v.node.size(), 1024));
  for (auto it = v.node.begin(); it != v.node.end(); ++it) {
    const YAML::Node item = *it;
    const YAML::Mark mark = item.IsNull() || item.Mark().is_null() ? v.mark : item.Mark();
    if (!r.visit(mark)) return std::nullopt;
    items.push_back(Val{item, mark});
  }
  return items;
}

// --- scalars -----------------------------------------------------------------------------------

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "empty";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Scalar:
      if (n.Tag() == "!") return "the quoted string " + quote(n.Scalar());
      return quote(n.Scalar());
    case YAML::NodeType::Undefined:
      break;
  }
  return "undefined";
}

std::optional<std::string> read_string(Reader& r, const Val& v, std::string_view what) {
  if (!r.visit(v.mark)) return std::nullopt;
  if (!v.node.IsScalar()) {
    r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), "a string");
    return std::nullopt;
  }
  return v.node.Scalar();
}

std::optional<std::string> read_id(Reader& r, const Val& v, std::string_view what) {
  if (!r.visit(v.mark)) return std::nullopt;
  if (!v.node.IsScalar() || !is_id(v.node.Scalar())) {
    r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), id_expectation());
    return std::nullopt;
  }
  return v.node.Scalar();
}

std::optional<bool> read_bool(Reader& r, const Val& v, std::string_view what) {
  if (!r.visit(v.mark)) return std::nullopt;
  if (v.node.IsScalar() && is_plain(v.node)) {
    const std::string& s = v.node.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), "true or false");
  return std::nullopt;
}

std::optional<std::int64_t> read_int(Reader& r, const Val& v, std::string_view what) {
  if (!r.visit(v.mark)) return std::nullopt;
  if (v.node.IsScalar() && is_plain(v.node)) {
    std::string_view s = v.node.Scalar();
    if (s.size() > 1 && s.front() == '+' && s[1] != '-') s.remove_prefix(1);
    std::int64_t out = 0;
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, out);
    if (ec == std::errc{} && ptr == end && !s.empty()) return out;
    if (ec == std::errc::result_out_of_range) {
      r.error(v.mark, fmt::format("{} is {}, which is out of range", what, describe(v.node)),
              "an integer between -9223372036854775808 and 9223372036854775807");
      return std::nullopt;
    }
  }
  r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), "an integer");
  return std::nullopt;
}

std::optional<double> read_real(Reader& r, const Val& v, std::string_view what) {
  if (!r.visit(v.mark)) return std::nullopt;
  if (v.node.IsScalar() && is_plain(v.node)) {
    std::string_view s = v.node.Scalar();
    if (names_non_finite(s)) {
      r.error(v.mark, fmt::format("{} is {}, which is not a finite number", what, describe(v.node)),
              "a finite real number");
      return std::nullopt;
    }
    if (s.size() > 1 && s.front() == '+' && s[1] != '-') s.remove_prefix(1);
    double out = 0.0;
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, out, std::chars_format::general);
    if (ec == std::errc::result_out_of_range || (ec == std::errc{} && ptr == end && !std::isfinite(out))) {
      r.error(v.mark, fmt::format("{} is {}, which is not a finite number", what, describe(v.node)),
              "a finite real number");
      return std::nullopt;
    }
    if (ec == std::errc{} && ptr == end && !s.empty()) return out;
  }
  r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), "a real number");
  return std::nullopt;
}

std::optional<double> read_unit(Reader& r, const Val& v, std::string_view what) {
  auto x = read_real(r, v, what);
  if (!x) return std::nullopt;
  if (*x < 0.0 || *x > 1.0) {
    r.error(v.mark, fmt::format("{} is {}, which is out of range", what, describe(v.node)),
            "a real number in [0, 1]");
    return std::nullopt;
  }
  return x;
}

std::optional<std::string> read_choice(Reader& r, const Val& v, std::string_view what,
                                       std::span<const std::string_view> choices) {
  if (!r.visit(v.mark)) return std::nullopt;
  const std::vector<std::string> names = to_strings(choices);
  if (!v.node.IsScalar()) {
    r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), expected_one_of(names, ""));
    return std::nullopt;
  }
  const std::string& s = v.node.Scalar();
  if (std::find(choices.begin(), choices.end(), s) == choices.end()) {
    r.error(v.mark, fmt::format("{} is {}", what, describe(v.node)), expected_one_of(names, s));
    return std::nullopt;
  }
  return s;
}

namespace {
std::optional<Point> read_point(Reader& r, const Val& v, std::string_view what) {
  const std::string expected = describe_type(ParamType::kPoint);
  if (!r.visit(v.mark)) return std::nullopt;
  if (!v.node.IsSequence() || v.node.size() != 2) {
    const std::string got =
        v.node.IsSequence() ? fmt::format("a list of {} items", v.node.size()) : describe(v.node);
    r.error(v.mark, fmt::format("{} is {}", what, got), expected);
    return std::nullopt;
  }
  auto items = open_list(r, v, what, expected);
  if (!items || items->size() != 2) return std::nullopt;
  auto x = read_real(r, (*items)[0], fmt::format("x of {}", what));
  auto y = read_real(r, (*items)[1], fmt::format("y of {}", what));
  if (!x || !y) return std::nullopt;
  return Point{*x, *y};
}

std::optional<Polygon> read_polygon(Reader& r, const Val& v, std::string_view what) {
  const std::string expected = describe_type(ParamType::kPolygon);
  auto items = open_list(r, v, what, expected);
  if (!items) return std::nullopt;
  if (items->size() < 3) {
    r.error(v.mark, fmt::format("{} has {} points", what, items->size()), expected);
    return std::nullopt;
  }
  Polygon poly;
  poly.reserve(items->size());
  bool good = true;
  for (std::size_t i = 0; i < items->size(); ++i) {
    auto p = read_point(r, (*items)[i], fmt::format("point {} of {}", i + 1, what));
    if (!p) {
      good = false;
      if (r.is_too_large()) break;
      continue;
    }
    poly.push_back(*p);
  }
  if (!good) return std::nullopt;
  return poly;
}
}  // namespace

std::string describe_type(ParamType type) {
  switch (type) {
    case ParamType::kBool:
      return "true or false";
    case ParamType::kInt:
      return "an integer";
    case ParamType::kReal:
      return "a real number";
    case ParamType::kString:
      return "a string";
    case ParamType::kPoint:
      return "a point [x, y]";
    case ParamType::kPolygon:
      return "a polygon [[x, y], ...] of at least 3 points";
  }
  return "a value";
}

std::optional<Value> read_value(Reader& r, const Val& v, ParamType type, std::string_view what) {
  switch (type) {
    case ParamType::kBool:
      if (auto b = read_bool(r, v, what)) return Value{*b};
      return std::nullopt;
    case ParamType::kInt:
      if (auto i = read_int(r, v, what)) return Value{*i};
      return std::nullopt;
    case ParamType::kReal:
      if (auto d = read_real(r, v, what)) return Value{*d};
      return std::nullopt;
    case ParamType::kString:
      if (auto s = read_string(r, v, what)) return Value{std::move(*s)};
      return std::nullopt;
    case ParamType::kPoint:
      if (auto p = read_point(r, v, what)) return Value{*p};
      return std::nullopt;
    case ParamType::kPolygon:
      if (auto p = read_polygon(r, v, what)) return Value{std::move(*p)};
      return std::nullopt;
  }
  return std::nullopt;
}

std::optional<Params> read_params(Reader& r, const Val& v, const std::vector<ParamSpec>& specs,
                                  std::string_view owner, bool require_all) {
  auto m = MapView::open(r, v, fmt::format("the parameters of {}", owner));
  if (!m) return std::nullopt;
  std::vector<std::string> names;
  names.reserve(specs.size());
  for (const auto& s : specs) names.push_back(s.name);
  Params out;
  bool good = true;
  for (const auto& [key, value] : m->entries()) {
    const std::string& name = key.name;  // (clang 14 cannot capture a structured binding)
    auto spec = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == name; });
    if (spec == specs.end()) {
      r.error(key.mark, fmt::format("unknown parameter {} of {}", quote(key.name), owner),
              names.empty() ? std::string("no parameters") : expected_one_of(names, key.name));
      good = false;
      continue;
    }
    auto x = read_value(r, value, spec->type, fmt::format("parameter '{}'", spec->name));
    if (!x) {
      good = false;
      if (r.is_too_large()) return std::nullopt;
      continue;
    }
    out.emplace(spec->name, std::move(*x));
  }
  if (require_all) {
    for (const auto& s : specs) {
      if (m->has(s.name)) continue;
      r.error(v.mark, fmt::format("missing parameter '{}' of {}", s.name, owner),
              fmt::format("{} (every parameter of {} is needed)", describe_type(s.type), owner));
      good = false;
    }
  }
  if (!good) return std::nullopt;
  return out;
}

Result<std::string> read_text_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    return fail(ErrorCode::kIo, "{}: error: cannot open the file ({}), expected a readable YAML file", path,
                ec ? ec.message() : std::string("no such file"));
  }
  if (!std::filesystem::is_regular_file(status)) {
    return fail(ErrorCode::kIo, "{}: error: not a regular file, expected a readable YAML file", path);
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return fail(ErrorCode::kIo, "{}: error: cannot read the file size ({})", path, ec.message());
  if (size > kMaxFileBytes) {
    return fail(ErrorCode::kTooLarge, "{}: error: the file is {} bytes, expected at most {} bytes (4 MiB)",
                path, size, kMaxFileBytes);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return fail(ErrorCode::kIo, "{}: error: cannot open the file ({}), expected a readable YAML file", path,
                std::generic_category().message(errno));
  }
  std::string text;
  text.resize(static_cast<std::size_t>(size));
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size) || in.bad()) {
    return fail(ErrorCode::kIo, "{}: error: reading the file failed, expected {} bytes", path, size);
  }
  // A file that grew while being read: the limit still holds.
  if (in.peek() != std::ifstream::traits_type::eof()) {
    return fail(ErrorCode::kIo,
                "{}: error: the file grew while being read, expected a file that stays as it is", path);
  }
  return text;
}

// --- names -------------------------------------------------------------------------------------

std::optional<std::string> closest(std::string_view word, std::span<const std::string> candidates) {
  if (word.empty() || word.size() > kMaxSuggestLength) return std::nullopt;
  const std::string lw = lower(word);
  std::optional<std::string> best;
  std::size_t best_score = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    if (c == word) continue;
    if (c.size() > word.size() + kMaxSuggestDistance || word.size() > c.size() + kMaxSuggestDistance)
      continue;
    // Case differences cost little: rank by the case-blind distance, then the exact one.
    const std::size_t blind = distance(lw, lower(c));
    if (blind > kMaxSuggestDistance) continue;
    const std::size_t score = blind * 100 + std::min<std::size_t>(distance(word, c), 99);
    if (score < best_score) {
      best_score = score;
      best = c;
    }
  }
  return best;
}

std::string expected_one_of(std::span<const std::string> candidates, std::string_view word) {
  std::string out = "one of: ";
  for (std::size_t i = 0; i < candidates.size() && i < kShownChoices; ++i) {
    if (i != 0) out += ", ";
    out += candidates[i];
  }
  if (candidates.size() > kShownChoices) out += fmt::format(", ... ({} in all)", candidates.size());
  if (auto c = closest(word, candidates)) out += fmt::format("; did you mean '{}'?", *c);
  return out;
}

std::optional<IdItem> open_id_item(Reader& r, const Val& v, std::string_view kind,
                                   std::span<const std::string_view> keys, NameTable* table) {
  auto m = MapView::open(r, v, std::string(kind));
  if (!m) return std::nullopt;
  IdItem item{std::move(*m), {}, v.mark};
  if (auto idv = item.map.require(r, "id", fmt::format("the {}'s name: {}", kind, id_expectation()))) {
    item.id_mark = idv->mark;
    if (auto id = read_id(r, *idv, fmt::format("the id of a {}", kind))) {
      item.id = *id;
      item.map.set_what(fmt::format("{} '{}'", kind, item.id));
      if (table != nullptr) table->declare(r, item.id, item.id_mark);
    }
  }
  item.map.check_keys(r, keys);
  return item;
}

bool NameTable::declare(Reader& r, const std::string& name, const YAML::Mark& at) {
  auto [it, inserted] = names_.emplace(name, at);
  if (inserted) return true;
  const SourceLocation first = r.where(it->second);
  const std::string previous =
      first.line > 0 ? fmt::format("first declared at line {}, column {}", first.line, first.column)
                     : std::string("already declared before this file");
  r.error(at, fmt::format("duplicate {} id {} ({})", kind_, quote(name), previous), "a unique id");
  return false;
}

bool NameTable::check(Reader& r, const std::string& name, const YAML::Mark& at) const {
  if (names_.contains(name)) return true;
  if (!r.reporting()) {
    r.count_error();
    return false;
  }
  if (names_.empty()) {
    r.error(at, fmt::format("unknown {} {}", kind_, quote(name)),
            fmt::format("a declared {} (none is declared)", kind_));
    return false;
  }
  std::vector<std::string> names;
  names.reserve(names_.size());
  for (const auto& [n, mark] : names_) names.push_back(n);
  r.error(at, fmt::format("unknown {} {}", kind_, quote(name)), expected_one_of(names, name));
  return false;
}

}  // namespace cadre::reorg::config::detail
