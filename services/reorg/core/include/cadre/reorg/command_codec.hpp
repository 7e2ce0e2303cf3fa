// The Raft log's command encodings (replicated.hpp's encode_command / decode_command use them):
// a compact binary format, written by encode_command since it replaced JSON, and the JSON
// format that journals written before still hold. The first byte tells them apart:
// kCommandBinaryV1 (0xB1, never the first byte of JSON text, a UTF-8 continuation byte) is the
// binary format version 1; 0xB0-0xBF are reserved for later versions (refused as unknown);
// anything else is read as JSON.
//
//   std::string bytes = encode_command_binary(c);      // == encode_command(c)
//   Result<Command> back = decode_command_binary(bytes);  // == c
//   Result<Command> old = decode_command(json_bytes);  // a journal's JSON entry still decodes
//
// Binary format v1 (integers are LEB128 varints, minimal length; i64 zigzag first; f64 8 bytes
// little-endian IEEE 754; str = varint length + UTF-8 bytes):
//   command  = 0xB1 varint(term) zigzag(time_ms) varint(n) envelope{n}
//   envelope = str(source) varint(incarnation) varint(seq) u8(flags: 1 note, 2 note_rejects)
//              [str(note)] input
//   input    = u8(kind) fields; kinds: 0 event str(class) params varint(goal); 1 achieved
//              varint(goal); 2 failed varint(goal); 3 agent_joined str(id) varint(n) str{n}
//              varint(m) (str(capability) f64){m}; 4 agent_lost str; 5 possesses str(agent)
//              str(capability) f64; 6 decommission str; 7 readmit str; 8 pin varint(goal)
//              str(agent); 9 unpin varint(goal); 10 forbid str(role) str(agent); 11 allow
//              str(role) str(agent); 12 reorganize u8(0 partial, 1 full)
//   params   = varint(n) (str(name) value){n}, names strictly ascending (bytewise)
//   value    = u8(type) payload; 0 bool u8(0|1); 1 int zigzag; 2 real f64; 3 string str;
//              4 point f64 f64; 5 polygon varint(n) (f64 f64){n}
// Canonical: a decoded command re-encodes to the same bytes (no overlong varint, no unknown
// flag, ascending unique names and capabilities, nothing after the last input).
//
// Both decoders accept the same commands: the binary one applies the JSON reader's checks (the
// limits of replicated.hpp, sources as is_valid_source, seq >= 1, a note of 1 to kMaxNoteBytes
// bytes, note_rejects only with a note, finite reals and points, capability levels in [0, 1],
// known kinds and modes) and, since JSON text is UTF-8, refuses a string that is not. Like the
// JSON encoder, the binary encoder writes a string that is not UTF-8 with U+FFFD in place of its
// bad bytes (nlohmann's replacement, so both encoders give the same command), and writes a NaN
// or an infinity as is, which makes the command undecodable as in JSON. Never throws; reads
// only inside the bytes; every problem is an Error (kTooLarge beyond the limits, else
// kInvalidInput) naming where ("inputs[3].input: ...").
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cadre/common/error.hpp"
#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg {

inline constexpr unsigned char kCommandBinaryV1 = 0xB1;
inline constexpr std::size_t kMaxNoteBytes = 1024;

[[nodiscard]] std::string encode_command_binary(const Command& c);
[[nodiscard]] Result<Command> decode_command_binary(std::string_view bytes);

// The JSON format (replicated.hpp describes it); decode_command reads it for old journals.
[[nodiscard]] std::string encode_command_json(const Command& c);
[[nodiscard]] Result<Command> decode_command_json(std::string_view bytes);

// Whether a note (Envelope::note) may be written: empty (none), or 1 to kMaxNoteBytes bytes.
[[nodiscard]] inline bool is_valid_note(std::string_view note) { return note.size() <= kMaxNoteBytes; }

}  // namespace cadre::reorg
