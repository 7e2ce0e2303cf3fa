// Binary encoding of libraft's messages and configurations, for a transport that carries bytes
// (the cadre/raft DDS topic) and for the store (a snapshot's configuration).
//
//   // in io->send: libraft's msg names the destination; the bytes name us, the sender
//   Result<std::string> bytes = encode_message(msg, self_id, self_address);
//   DecodedMessage d;                       // not copyable or movable: construct it in place
//   if (decode_message(*bytes, d)) recv_cb(io, &d.message);   // libraft now owns d's memory
//
// Format (little-endian fixed-width integers; a string is a u16 length and its bytes):
//   message  = magic "CRM1", type u8 (RAFT_IO_*), sender id u64, sender address string, body
//   request_vote           term, candidate_id, last_log_index, last_log_term u64,
//                          flags u8 (bit 0 disrupt_leader, bit 1 pre_vote, others 0)
//   request_vote_result    term u64, vote_granted u8 (0/1), pre_vote u8 (raft_tribool: 0/1/2)
//   append_entries         term, prev_log_index, prev_log_term, leader_commit u64, count u32,
//                          entries, each (term u64, type u8 (RAFT_COMMAND/BARRIER/CHANGE),
//                          length u32, bytes)
//   append_entries_result  term, rejected, last_log_index u64
//   install_snapshot       term, last_index, last_term u64, conf, conf_index u64,
//                          data (length u32, bytes)
//   timeout_now            term, last_log_index, last_log_term u64
//   configuration (conf, and encode_configuration alone, no magic) = count u32, then per server
//                          id u64 (> 0), role u8 (RAFT_STANDBY/VOTER/SPARE), address string;
//                          ids and addresses unique (raft_configuration_add's rules)
// This is not libraft's own configuration format: a RAFT_CHANGE log entry (the bootstrap entry
// too) must carry raft_configuration_encode() bytes, which libraft decodes itself at raft_start
// (src/start.c, configurationDecode). encode_configuration is for what only cadre reads (a
// snapshot's configuration in the store).
// Addresses hold no NUL byte (they become C strings). The destination is not encoded: the
// transport addresses the bytes. The encoding is canonical: decode accepts exactly what encode
// produces, so decode-then-encode gives back the same bytes.
//
// Errors: decode_message / decode_configuration check every length against what is left and
// the limits below and return kTooLarge (a count or length beyond a limit, or a message longer
// than kMaxMessageBytes) or kInvalidInput (bad magic, unknown type, truncated, trailing bytes,
// a bad flag/role/type value, duplicate id/address, NUL in an address), naming the field; they
// never read past the input. kInternal if raft_malloc fails. The encoders fail with the same
// codes for what the decoder would refuse (e.g. more than kMaxEntriesPerMessage entries: libraft
// sends every entry a follower lacks in one message, so the io must report that send as failed).
//
// Memory: decode_message allocates what libraft takes ownership of in recv_cb with raft_malloc,
// as libraft's own io (uv) does, and as libraft frees it (entryBatchesDestroy, or
// raft_free(entries[0].batch) + raft_free(entries)): for append_entries with n_entries > 0, one
// raft_malloc'd batch holding every entry's payload (entries[i].batch = that batch, never NULL,
// even when all payloads are empty; entries[i].buf.base points into it) and a raft_malloc'd
// entries array; with n_entries == 0, entries == NULL and no batch. For install_snapshot, a
// raft_malloc'd data buffer (non-NULL, even for empty data) and a configuration built with
// raft_configuration_add. release_message frees all of it (for a message not handed to
// libraft); a decoding error releases by itself and leaves `out` empty.
// Thread-safety: pure functions (raft_malloc must be thread-safe if called from several threads).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cadre/common/error.hpp"
#include "cadre/reorg/raft/libraft.hpp"

namespace cadre::reorg::raft {

inline constexpr std::size_t kMaxEntriesPerMessage = 1u << 16;
inline constexpr std::size_t kMaxEntryBytes = 64u << 20;
inline constexpr std::size_t kMaxMessageBytes = 512u << 20;  // the whole encoded message
inline constexpr std::size_t kMaxServers = 64;
inline constexpr std::size_t kMaxAddressBytes = 256;

// `m` as libraft gave it to io->send (m.server_id / m.server_address, the destination, are not
// encoded); sender_id (> 0) and sender_address are this server's.
[[nodiscard]] Result<std::string> encode_message(const raft_message& m, raft_id sender_id,
                                                 std::string_view sender_address);

struct DecodedMessage {
  DecodedMessage() = default;
  // message.server_address points into `address`: moving or copying would leave it dangling.
  DecodedMessage(const DecodedMessage&) = delete;
  DecodedMessage& operator=(const DecodedMessage&) = delete;

  raft_message message{};   // server_id = the sender; server_address = address.c_str()
  std::string address;
};
// Whatever `out` held before is overwritten, not released. On success `out` owns raft_malloc'd
// memory as described above (hand message to recv_cb or call release_message). On failure
// nothing is left allocated and out.message is zeroed.
[[nodiscard]] Result<void> decode_message(std::string_view bytes, DecodedMessage& out);
// Frees what decode_message allocated in `m` and empties those fields (entries = NULL,
// n_entries = 0; conf empty, data {NULL, 0}), so a second call does nothing.
void release_message(raft_message& m);

[[nodiscard]] Result<std::string> encode_configuration(const raft_configuration& c);
// `out` must be raft_configuration_init'ed and empty; on failure it is left empty.
[[nodiscard]] Result<void> decode_configuration(std::string_view bytes, raft_configuration& out);

}  // namespace cadre::reorg::raft
