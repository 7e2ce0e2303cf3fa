#include "cadre/reorg/raft/codec.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <optional>

namespace cadre::reorg::raft {
namespace {

constexpr std::array<char, 4> kMagic{'C', 'R', 'M', '1'};
constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);

constexpr std::string_view kMessageWhat = "raft message";
constexpr std::string_view kConfigurationWhat = "raft configuration";

// Sizes of the fixed parts (format in codec.hpp).
constexpr std::size_t kStringHeader = 2;
constexpr std::size_t kServerFixed = 8 + 1 + kStringHeader;
constexpr std::size_t kEntryFixed = 8 + 1 + 4;
constexpr std::size_t kMessageHeaderFixed = kMagic.size() + 1 + 8 + kStringHeader;

constexpr std::uint8_t kFlagDisruptLeader = 1u << 0;
constexpr std::uint8_t kFlagPreVote = 1u << 1;

std::string_view type_name(unsigned type) {
  switch (type) {
    case RAFT_IO_APPEND_ENTRIES: return "append_entries";
    case RAFT_IO_APPEND_ENTRIES_RESULT: return "append_entries_result";
    case RAFT_IO_REQUEST_VOTE: return "request_vote";
    case RAFT_IO_REQUEST_VOTE_RESULT: return "request_vote_result";
    case RAFT_IO_INSTALL_SNAPSHOT: return "install_snapshot";
    case RAFT_IO_TIMEOUT_NOW: return "timeout_now";
    default: return {};
  }
}

bool valid_entry_type(unsigned type) {
  return type == RAFT_COMMAND || type == RAFT_BARRIER || type == RAFT_CHANGE;
}

bool valid_role(int role) { return role == RAFT_STANDBY || role == RAFT_VOTER || role == RAFT_SPARE; }

// A field name for error messages: "append_entries.entries[3].term".
struct Field {
  std::string_view name;
  std::size_t index = kNoIndex;
  std::string_view sub{};
};

std::string describe(const Field& f) {
  std::string s(f.name);
  if (f.index != kNoIndex) s += fmt::format("[{}]", f.index);
  if (!f.sub.empty()) {
    s += '.';
    s += f.sub;
  }
  return s;
}

void clear(raft_message& m) { std::memset(&m, 0, sizeof m); }

// ---- writing ---------------------------------------------------------------------------------

class Writer {
 public:
  explicit Writer(std::size_t size) { out_.reserve(size); }
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void bytes(const void* p, std::size_t n) {
    if (n > 0) out_.append(static_cast<const char*>(p), n);
  }
  void string(std::string_view s) {
    u16(static_cast<std::uint16_t>(s.size()));
    bytes(s.data(), s.size());
  }
  std::string take() { return std::move(out_); }

 private:
  void put(std::uint64_t v, std::size_t width) {
    for (std::size_t i = 0; i < width; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  }
  std::string out_;
};

// Checks an address against the limits; `field` names it in the error.
Result<void> check_address(std::string_view what, std::string_view address, const Field& field) {
  if (address.size() > kMaxAddressBytes)
    return fail(ErrorCode::kTooLarge, "{}: {} is {} bytes, more than {}", what, describe(field), address.size(),
                kMaxAddressBytes);
  if (address.find('\0') != std::string_view::npos)
    return fail(ErrorCode::kInvalidInput, "{}: {} holds a NUL byte", what, describe(field));
  return {};
}

// Validates `c` as decode would and returns the size of its encoding.
Result<std::size_t> configuration_size(std::string_view what, const raft_configuration& c, std::string_view name) {
  if (c.n > kMaxServers)
    return fail(ErrorCode::kTooLarge, "{}: {} has {} servers, more than {}", what, name, c.n, kMaxServers);
  if (c.n > 0 && c.servers == nullptr)
    return fail(ErrorCode::kInvalidInput, "{}: {} has {} servers and no array", what, name, c.n);
  std::size_t size = 4;
  for (std::size_t i = 0; i < c.n; ++i) {
    const raft_server& s = c.servers[i];
    if (s.id == 0) return fail(ErrorCode::kInvalidInput, "{}: {} is 0", what, describe({name, i, "id"}));
    if (!valid_role(s.role))
      return fail(ErrorCode::kInvalidInput, "{}: {} {} is not a raft role", what,
                  describe({name, i, "role"}), s.role);
    if (s.address == nullptr)
      return fail(ErrorCode::kInvalidInput, "{}: {} is NULL", what, describe({name, i, "address"}));
    const std::string_view address(s.address);
    if (auto ok = check_address(what, address, {name, i, "address"}); !ok) return std::unexpected(ok.error());
    for (std::size_t j = 0; j < i; ++j) {
      if (c.servers[j].id == s.id)
        return fail(ErrorCode::kInvalidInput, "{}: {} {} appears twice", what, describe({name, i, "id"}), s.id);
      if (address == c.servers[j].address)
        return fail(ErrorCode::kInvalidInput, "{}: {} '{}' appears twice", what, describe({name, i, "address"}),
                    address);
    }
    size += kServerFixed + address.size();
  }
  return size;
}

void write_configuration(Writer& w, const raft_configuration& c) {
  w.u32(c.n);
  for (std::size_t i = 0; i < c.n; ++i) {
    w.u64(c.servers[i].id);
    w.u8(static_cast<std::uint8_t>(c.servers[i].role));
    w.string(c.servers[i].address);
  }
}

// Validates an append_entries as decode would; returns the size of its body.
Result<std::size_t> append_entries_size(const raft_append_entries& a) {
  if (a.n_entries > kMaxEntriesPerMessage)
    return fail(ErrorCode::kTooLarge, "{}: append_entries has {} entries, more than {}", kMessageWhat, a.n_entries,
                kMaxEntriesPerMessage);
  if (a.n_entries > 0 && a.entries == nullptr)
    return fail(ErrorCode::kInvalidInput, "{}: append_entries has {} entries and no array", kMessageWhat,
                a.n_entries);
  std::size_t size = 4 * 8 + 4;
  for (std::size_t i = 0; i < a.n_entries; ++i) {
    const raft_entry& e = a.entries[i];
    if (!valid_entry_type(e.type))
      return fail(ErrorCode::kInvalidInput, "{}: {} {} is not a raft entry type", kMessageWhat,
                  describe({"append_entries.entries", i, "type"}), e.type);
    if (e.buf.len > kMaxEntryBytes)
      return fail(ErrorCode::kTooLarge, "{}: {} is {} bytes, more than {}", kMessageWhat,
                  describe({"append_entries.entries", i, "buf"}), e.buf.len, kMaxEntryBytes);
    if (e.buf.len > 0 && e.buf.base == nullptr)
      return fail(ErrorCode::kInvalidInput, "{}: {} has {} bytes and no data", kMessageWhat,
                  describe({"append_entries.entries", i, "buf"}), e.buf.len);
    size += kEntryFixed + e.buf.len;  // at most 2^16 * (2^26 + 13): no overflow
  }
  return size;
}

// ---- reading ---------------------------------------------------------------------------------

// Reads little-endian integers and byte runs; the first read past the end records a truncation
// error and every later read returns 0 / empty. Callers check ok() before they act on a value.
class Reader {
 public:
  Reader(std::string_view in, std::string_view what, std::size_t pos = 0) : in_(in), what_(what), pos_(pos) {}

  std::uint8_t u8(const Field& f) { return static_cast<std::uint8_t>(get(1, f)); }
  std::uint16_t u16(const Field& f) { return static_cast<std::uint16_t>(get(2, f)); }
  std::uint32_t u32(const Field& f) { return static_cast<std::uint32_t>(get(4, f)); }
  std::uint64_t u64(const Field& f) { return get(8, f); }
  std::string_view bytes(std::size_t n, const Field& f) {
    if (!take(n, f)) return {};
    return in_.substr(pos_ - n, n);
  }

  [[nodiscard]] bool ok() const { return !error_.has_value(); }
  [[nodiscard]] std::unexpected<Error> error() const { return std::unexpected(*error_); }
  [[nodiscard]] std::size_t pos() const { return pos_; }
  [[nodiscard]] std::size_t left() const { return in_.size() - pos_; }
  [[nodiscard]] std::string_view what() const { return what_; }
  // A reader over the same input from `pos` on (for a second pass).
  [[nodiscard]] Reader at(std::size_t pos) const { return Reader(in_, what_, pos); }

 private:
  bool take(std::size_t n, const Field& f) {
    if (error_) return false;
    if (n > left()) {
      error_ = Error{ErrorCode::kInvalidInput, fmt::format("{}: truncated at {}: needs {} bytes at offset {}, {} left",
                                                           what_, describe(f), n, pos_, left())};
      return false;
    }
    pos_ += n;
    return true;
  }
  std::uint64_t get(std::size_t width, const Field& f) {
    if (!take(width, f)) return 0;
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < width; ++i)
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in_[pos_ - width + i])) << (8 * i);
    return v;
  }

  std::string_view in_;
  std::string_view what_;
  std::size_t pos_ = 0;
  std::optional<Error> error_;
};

// Reads an address string (the u16 length and the bytes).
Result<std::string_view> read_address(Reader& r, const Field& f) {
  const std::size_t len = r.u16(f);
  if (!r.ok()) return r.error();
  if (len > kMaxAddressBytes)
    return fail(ErrorCode::kTooLarge, "{}: {} is {} bytes, more than {}", r.what(), describe(f), len,
                kMaxAddressBytes);
  const std::string_view address = r.bytes(len, f);
  if (!r.ok()) return r.error();
  if (auto ok = check_address(r.what(), address, f); !ok) return std::unexpected(ok.error());
  return address;
}

Result<void> read_servers(Reader& r, raft_configuration& out, std::string_view name) {
  const std::uint32_t count = r.u32({name, kNoIndex, "count"});
  if (!r.ok()) return r.error();
  if (count > kMaxServers)
    return fail(ErrorCode::kTooLarge, "{}: {} has {} servers, more than {}", r.what(), name, count, kMaxServers);
  for (std::size_t i = 0; i < count; ++i) {
    const raft_id id = r.u64({name, i, "id"});
    const int role = r.u8({name, i, "role"});
    auto address = read_address(r, {name, i, "address"});
    if (!address) return std::unexpected(address.error());
    if (id == 0) return fail(ErrorCode::kInvalidInput, "{}: {} is 0", r.what(), describe({name, i, "id"}));
    if (!valid_role(role))
      return fail(ErrorCode::kInvalidInput, "{}: {} {} is not a raft role", r.what(), describe({name, i, "role"}),
                  role);
    std::array<char, kMaxAddressBytes + 1> c_address{};
    std::copy(address->begin(), address->end(), c_address.begin());
    switch (const int rv = raft_configuration_add(&out, id, c_address.data(), role)) {
      case 0: break;
      case RAFT_DUPLICATEID:
        return fail(ErrorCode::kInvalidInput, "{}: {} {} appears twice", r.what(), describe({name, i, "id"}), id);
      case RAFT_DUPLICATEADDRESS:
        return fail(ErrorCode::kInvalidInput, "{}: {} '{}' appears twice", r.what(), describe({name, i, "address"}),
                    *address);
      case RAFT_NOMEM: return fail(ErrorCode::kInternal, "{}: out of memory at {}", r.what(), describe({name, i}));
      default:
        return fail(ErrorCode::kInternal, "{}: raft_configuration_add at {}: {}", r.what(), describe({name, i}),
                    raft_strerror(rv));
    }
  }
  return {};
}

// read_servers that leaves `out` empty on failure.
Result<void> read_configuration(Reader& r, raft_configuration& out, std::string_view name) {
  auto ok = read_servers(r, out, name);
  if (!ok) {
    raft_configuration_close(&out);
    raft_configuration_init(&out);
  }
  return ok;
}

struct EntryHeader {
  raft_term term = 0;
  unsigned short type = 0;
  std::string_view data;  // the payload, in the input
};

// One entry's header and a step over its payload, validated.
Result<EntryHeader> read_entry(Reader& r, std::size_t i) {
  constexpr std::string_view kName = "append_entries.entries";
  EntryHeader h;
  h.term = r.u64({kName, i, "term"});
  h.type = r.u8({kName, i, "type"});
  const std::size_t len = r.u32({kName, i, "length"});
  if (!r.ok()) return r.error();
  if (!valid_entry_type(h.type))
    return fail(ErrorCode::kInvalidInput, "{}: {} {} is not a raft entry type", r.what(), describe({kName, i, "type"}),
                h.type);
  if (len > kMaxEntryBytes)
    return fail(ErrorCode::kTooLarge, "{}: {} is {} bytes, more than {}", r.what(), describe({kName, i, "length"}),
                len, kMaxEntryBytes);
  h.data = r.bytes(len, {kName, i, "data"});
  if (!r.ok()) return r.error();
  return h;
}

Result<void> read_append_entries(Reader& r, raft_append_entries& a) {
  a.term = r.u64({"append_entries.term"});
  a.prev_log_index = r.u64({"append_entries.prev_log_index"});
  a.prev_log_term = r.u64({"append_entries.prev_log_term"});
  a.leader_commit = r.u64({"append_entries.leader_commit"});
  const std::uint32_t count = r.u32({"append_entries.count"});
  if (!r.ok()) return r.error();
  if (count > kMaxEntriesPerMessage)
    return fail(ErrorCode::kTooLarge, "{}: append_entries has {} entries, more than {}", r.what(), count,
                kMaxEntriesPerMessage);
  // First pass: validate every entry before allocating anything.
  const std::size_t first = r.pos();
  std::size_t total = 0;
  for (std::size_t i = 0; i < count; ++i) {
    auto h = read_entry(r, i);
    if (!h) return std::unexpected(h.error());
    total += h->data.size();
  }
  a.entries = nullptr;
  a.n_entries = 0;
  if (count == 0) return {};  // libraft: no entries -> entries == NULL, no batch
  // libraft frees entries[i].batch (never NULL) and the array: one batch, as its uv io does.
  auto* batch = static_cast<std::uint8_t*>(raft_malloc(std::max<std::size_t>(total, 1)));
  if (batch == nullptr) return fail(ErrorCode::kInternal, "{}: out of memory for {} entry bytes", r.what(), total);
  auto* entries = static_cast<raft_entry*>(raft_malloc(count * sizeof(raft_entry)));
  if (entries == nullptr) {
    raft_free(batch);
    return fail(ErrorCode::kInternal, "{}: out of memory for {} entries", r.what(), count);
  }
  // Second pass over what the first validated: it cannot fail.
  Reader again = r.at(first);
  std::size_t offset = 0;
  for (std::size_t i = 0; i < count; ++i) {
    auto h = read_entry(again, i);
    CADRE_EXPECTS(h.has_value());
    raft_entry& e = entries[i];
    e.term = h->term;
    e.type = h->type;
    e.buf.len = h->data.size();
    e.buf.base = batch + offset;  // an empty payload points into the batch too, never NULL
    e.batch = batch;
    if (!h->data.empty()) std::memcpy(batch + offset, h->data.data(), h->data.size());
    offset += h->data.size();
  }
  CADRE_EXPECTS(again.pos() == r.pos());
  a.entries = entries;
  a.n_entries = count;
  return {};
}

Result<void> read_install_snapshot(Reader& r, raft_install_snapshot& s) {
  s.term = r.u64({"install_snapshot.term"});
  s.last_index = r.u64({"install_snapshot.last_index"});
  s.last_term = r.u64({"install_snapshot.last_term"});
  if (!r.ok()) return r.error();
  raft_configuration_init(&s.conf);
  if (auto ok = read_configuration(r, s.conf, "install_snapshot.conf.servers"); !ok) return ok;
  s.conf_index = r.u64({"install_snapshot.conf_index"});
  const std::size_t len = r.u32({"install_snapshot.data.length"});
  const std::string_view data = r.bytes(len, {"install_snapshot.data"});
  if (!r.ok()) return r.error();  // the caller releases conf
  void* base = raft_malloc(std::max<std::size_t>(len, 1));
  if (base == nullptr) return fail(ErrorCode::kInternal, "{}: out of memory for {} snapshot bytes", r.what(), len);
  if (len > 0) std::memcpy(base, data.data(), len);
  s.data.base = base;
  s.data.len = len;
  return {};
}

Result<void> read_bool(Reader& r, const Field& f, bool& out) {
  const std::uint8_t v = r.u8(f);
  if (!r.ok()) return r.error();
  if (v > 1) return fail(ErrorCode::kInvalidInput, "{}: {} is {}, not 0 or 1", r.what(), describe(f), v);
  out = v == 1;
  return {};
}

// Everything after the sender: the type's fields, then no more bytes.
Result<void> read_body(Reader& r, raft_message& m) {
  switch (m.type) {
    case RAFT_IO_REQUEST_VOTE: {
      raft_request_vote& v = m.request_vote;
      v.term = r.u64({"request_vote.term"});
      v.candidate_id = r.u64({"request_vote.candidate_id"});
      v.last_log_index = r.u64({"request_vote.last_log_index"});
      v.last_log_term = r.u64({"request_vote.last_log_term"});
      const std::uint8_t flags = r.u8({"request_vote.flags"});
      if (!r.ok()) return r.error();
      if ((flags & ~(kFlagDisruptLeader | kFlagPreVote)) != 0)
        return fail(ErrorCode::kInvalidInput, "{}: request_vote.flags {:#x} has unknown bits", r.what(), flags);
      v.disrupt_leader = (flags & kFlagDisruptLeader) != 0;
      v.pre_vote = (flags & kFlagPreVote) != 0;
      break;
    }
    case RAFT_IO_REQUEST_VOTE_RESULT: {
      raft_request_vote_result& v = m.request_vote_result;
      v.term = r.u64({"request_vote_result.term"});
      if (auto ok = read_bool(r, {"request_vote_result.vote_granted"}, v.vote_granted); !ok) return ok;
      const std::uint8_t pre_vote = r.u8({"request_vote_result.pre_vote"});
      if (!r.ok()) return r.error();
      switch (pre_vote) {
        case raft_tribool_unknown: v.pre_vote = raft_tribool_unknown; break;
        case raft_tribool_true: v.pre_vote = raft_tribool_true; break;
        case raft_tribool_false: v.pre_vote = raft_tribool_false; break;
        default:
          return fail(ErrorCode::kInvalidInput, "{}: request_vote_result.pre_vote {} is not a raft_tribool",
                      r.what(), pre_vote);
      }
      break;
    }
    case RAFT_IO_APPEND_ENTRIES:
      if (auto ok = read_append_entries(r, m.append_entries); !ok) return ok;
      break;
    case RAFT_IO_APPEND_ENTRIES_RESULT: {
      raft_append_entries_result& v = m.append_entries_result;
      v.term = r.u64({"append_entries_result.term"});
      v.rejected = r.u64({"append_entries_result.rejected"});
      v.last_log_index = r.u64({"append_entries_result.last_log_index"});
      if (!r.ok()) return r.error();
      break;
    }
    case RAFT_IO_INSTALL_SNAPSHOT:
      if (auto ok = read_install_snapshot(r, m.install_snapshot); !ok) return ok;
      break;
    case RAFT_IO_TIMEOUT_NOW: {
      raft_timeout_now& v = m.timeout_now;
      v.term = r.u64({"timeout_now.term"});
      v.last_log_index = r.u64({"timeout_now.last_log_index"});
      v.last_log_term = r.u64({"timeout_now.last_log_term"});
      if (!r.ok()) return r.error();
      break;
    }
    default: CADRE_EXPECTS(false);
  }
  if (r.left() != 0)
    return fail(ErrorCode::kInvalidInput, "{}: {} trailing bytes after the {} at offset {}", r.what(), r.left(),
                type_name(m.type), r.pos());
  return {};
}

Result<void> read_message(std::string_view bytes, DecodedMessage& out) {
  if (bytes.size() > kMaxMessageBytes)
    return fail(ErrorCode::kTooLarge, "{}: {} bytes, more than {}", kMessageWhat, bytes.size(), kMaxMessageBytes);
  Reader r(bytes, kMessageWhat);
  const std::string_view magic = r.bytes(kMagic.size(), {"magic"});
  if (!r.ok()) return r.error();
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin()))
    return fail(ErrorCode::kInvalidInput, "{}: bad magic (not \"CRM1\")", kMessageWhat);
  const std::uint8_t type = r.u8({"type"});
  const raft_id sender = r.u64({"sender.id"});
  if (!r.ok()) return r.error();
  if (type_name(type).empty()) return fail(ErrorCode::kInvalidInput, "{}: unknown message type {}", kMessageWhat, type);
  if (sender == 0) return fail(ErrorCode::kInvalidInput, "{}: sender.id is 0", kMessageWhat);
  auto address = read_address(r, {"sender.address"});
  if (!address) return std::unexpected(address.error());
  out.address.assign(*address);
  out.message.type = type;
  out.message.server_id = sender;
  out.message.server_address = out.address.c_str();
  return read_body(r, out.message);
}

}  // namespace

// ---- the interface ---------------------------------------------------------------------------

Result<std::string> encode_message(const raft_message& m, raft_id sender_id, std::string_view sender_address) {
  if (type_name(m.type).empty())
    return fail(ErrorCode::kInvalidInput, "{}: unknown message type {}", kMessageWhat, m.type);
  if (sender_id == 0) return fail(ErrorCode::kInvalidInput, "{}: sender.id is 0", kMessageWhat);
  if (auto ok = check_address(kMessageWhat, sender_address, {"sender.address"}); !ok)
    return std::unexpected(ok.error());
  std::size_t body = 0;
  switch (m.type) {
    case RAFT_IO_REQUEST_VOTE: body = 4 * 8 + 1; break;
    case RAFT_IO_REQUEST_VOTE_RESULT: {
      const auto pre_vote = static_cast<unsigned>(m.request_vote_result.pre_vote);
      if (pre_vote > static_cast<unsigned>(raft_tribool_false))
        return fail(ErrorCode::kInvalidInput, "{}: request_vote_result.pre_vote {} is not a raft_tribool",
                    kMessageWhat, pre_vote);
      body = 8 + 1 + 1;
      break;
    }
    case RAFT_IO_APPEND_ENTRIES: {
      auto size = append_entries_size(m.append_entries);
      if (!size) return std::unexpected(size.error());
      body = *size;
      break;
    }
    case RAFT_IO_APPEND_ENTRIES_RESULT: body = 3 * 8; break;
    case RAFT_IO_INSTALL_SNAPSHOT: {
      const raft_install_snapshot& s = m.install_snapshot;
      auto conf = configuration_size(kMessageWhat, s.conf, "install_snapshot.conf.servers");
      if (!conf) return std::unexpected(conf.error());
      if (s.data.len > kMaxMessageBytes)
        return fail(ErrorCode::kTooLarge, "{}: install_snapshot.data is {} bytes, more than {}", kMessageWhat,
                    s.data.len, kMaxMessageBytes);
      if (s.data.len > 0 && s.data.base == nullptr)
        return fail(ErrorCode::kInvalidInput, "{}: install_snapshot.data has {} bytes and no data", kMessageWhat,
                    s.data.len);
      body = 3 * 8 + *conf + 8 + 4 + s.data.len;
      break;
    }
    case RAFT_IO_TIMEOUT_NOW: body = 3 * 8; break;
    default: CADRE_EXPECTS(false);
  }
  const std::size_t total = kMessageHeaderFixed + sender_address.size() + body;
  if (total > kMaxMessageBytes)
    return fail(ErrorCode::kTooLarge, "{}: the {} would be {} bytes, more than {}", kMessageWhat, type_name(m.type),
                total, kMaxMessageBytes);

  Writer w(total);
  w.bytes(kMagic.data(), kMagic.size());
  w.u8(static_cast<std::uint8_t>(m.type));
  w.u64(sender_id);
  w.string(sender_address);
  switch (m.type) {
    case RAFT_IO_REQUEST_VOTE: {
      const raft_request_vote& v = m.request_vote;
      w.u64(v.term);
      w.u64(v.candidate_id);
      w.u64(v.last_log_index);
      w.u64(v.last_log_term);
      w.u8(static_cast<std::uint8_t>((v.disrupt_leader ? kFlagDisruptLeader : 0u) | (v.pre_vote ? kFlagPreVote : 0u)));
      break;
    }
    case RAFT_IO_REQUEST_VOTE_RESULT: {
      const raft_request_vote_result& v = m.request_vote_result;
      w.u64(v.term);
      w.u8(static_cast<std::uint8_t>(v.vote_granted ? 1u : 0u));
      w.u8(static_cast<std::uint8_t>(v.pre_vote));
      break;
    }
    case RAFT_IO_APPEND_ENTRIES: {
      const raft_append_entries& a = m.append_entries;
      w.u64(a.term);
      w.u64(a.prev_log_index);
      w.u64(a.prev_log_term);
      w.u64(a.leader_commit);
      w.u32(a.n_entries);
      for (std::size_t i = 0; i < a.n_entries; ++i) {
        const raft_entry& e = a.entries[i];
        w.u64(e.term);
        w.u8(static_cast<std::uint8_t>(e.type));
        w.u32(static_cast<std::uint32_t>(e.buf.len));
        w.bytes(e.buf.base, e.buf.len);
      }
      break;
    }
    case RAFT_IO_APPEND_ENTRIES_RESULT: {
      const raft_append_entries_result& v = m.append_entries_result;
      w.u64(v.term);
      w.u64(v.rejected);
      w.u64(v.last_log_index);
      break;
    }
    case RAFT_IO_INSTALL_SNAPSHOT: {
      const raft_install_snapshot& s = m.install_snapshot;
      w.u64(s.term);
      w.u64(s.last_index);
      w.u64(s.last_term);
      write_configuration(w, s.conf);
      w.u64(s.conf_index);
      w.u32(static_cast<std::uint32_t>(s.data.len));
      w.bytes(s.data.base, s.data.len);
      break;
    }
    case RAFT_IO_TIMEOUT_NOW: {
      const raft_timeout_now& v = m.timeout_now;
      w.u64(v.term);
      w.u64(v.last_log_index);
      w.u64(v.last_log_term);
      break;
    }
    default: CADRE_EXPECTS(false);
  }
  std::string out = w.take();
  CADRE_EXPECTS(out.size() == total);
  return out;
}

Result<void> decode_message(std::string_view bytes, DecodedMessage& out) {
  clear(out.message);
  out.address.clear();
  auto ok = read_message(bytes, out);
  if (!ok) {
    release_message(out.message);
    clear(out.message);
    out.address.clear();
  }
  return ok;
}

void release_message(raft_message& m) {
  switch (m.type) {
    case RAFT_IO_APPEND_ENTRIES: {
      raft_append_entries& a = m.append_entries;
      if (a.entries != nullptr) {
        void* freed = nullptr;  // entries of one batch are consecutive (libraft's entryBatchesDestroy)
        for (std::size_t i = 0; i < a.n_entries; ++i) {
          if (a.entries[i].batch != nullptr && a.entries[i].batch != freed) {
            freed = a.entries[i].batch;
            raft_free(freed);
          }
        }
        raft_free(a.entries);
      }
      a.entries = nullptr;
      a.n_entries = 0;
      break;
    }
    case RAFT_IO_INSTALL_SNAPSHOT: {
      raft_install_snapshot& s = m.install_snapshot;
      raft_configuration_close(&s.conf);
      raft_configuration_init(&s.conf);
      raft_free(s.data.base);
      s.data.base = nullptr;
      s.data.len = 0;
      break;
    }
    default: break;
  }
}

Result<std::string> encode_configuration(const raft_configuration& c) {
  auto size = configuration_size(kConfigurationWhat, c, "servers");
  if (!size) return std::unexpected(size.error());
  Writer w(*size);
  write_configuration(w, c);
  return w.take();
}

Result<void> decode_configuration(std::string_view bytes, raft_configuration& out) {
  CADRE_EXPECTS(out.n == 0 && out.servers == nullptr);
  Reader r(bytes, kConfigurationWhat);
  if (auto ok = read_configuration(r, out, "servers"); !ok) return ok;
  if (r.left() != 0) {
    raft_configuration_close(&out);
    raft_configuration_init(&out);
    return fail(ErrorCode::kInvalidInput, "{}: {} trailing bytes after the servers at offset {}", kConfigurationWhat,
                r.left(), r.pos());
  }
  return {};
}

}  // namespace cadre::reorg::raft
