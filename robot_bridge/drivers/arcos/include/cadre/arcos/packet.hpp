// ARCOS/P2OS packet framing: the checksum, whole-frame encode/decode, and a streaming decoder.
//
//   std::vector<std::uint8_t> frame = encode_frame(payload);          // FA FB N payload CS_hi CS_lo
//   StreamDecoder dec;
//   dec.feed(bytes_from_read);                                        // any chunking
//   while (auto r = dec.next()) {                                     // nullopt: need more bytes
//     if (!*r) { log((*r).error().message); continue; }               // bad frame, already skipped
//     handle(**r);                                                    // a Packet
//   }
//
// Facts (notes §1.2): header 0xFA 0xFB; count N = bytes after the count byte, checksum included,
// read as UNSIGNED (CONFIG replies have N = 0x89; a signed read was AriaCoda issue #15); checksum
// over the payload only: big-endian 16-bit sum of byte pairs (first byte high), a trailing odd byte
// XORed into the low byte, sent high byte first. Every other integer in a payload is little-endian.
// Limits chosen here: N in [3, kMaxCount] (p2os refuses frames over 200 bytes, ARIA data over 200
// bytes); a count outside is a framing error, the decoder skips the header and rescans.
// Unlike ROS p2os (whose Check() effectively ignores the high byte), the full 16 bits are compared.
// Pure functions and a value type: no I/O. Thread-safety: a StreamDecoder belongs to one thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/common/error.hpp"

namespace cadre::arcos {

inline constexpr std::uint8_t kHeader1 = 0xFA;
inline constexpr std::uint8_t kHeader2 = 0xFB;
inline constexpr std::size_t kMinCount = 3;      // one payload byte (command / type) + checksum
inline constexpr std::size_t kMaxCount = 200;    // our limit; frames are at most 203 bytes
inline constexpr std::size_t kMaxPayload = kMaxCount - 2;
inline constexpr std::size_t kMaxFrame = kMaxCount + 3;

// One decoded packet: `type` is the first payload byte (a command number client->robot, a packet
// type robot->client), `data` the rest of the payload (checksum removed).
struct Packet {
  std::uint8_t type = 0;
  std::vector<std::uint8_t> data;
  friend bool operator==(const Packet&, const Packet&) = default;
};

// The ARCOS checksum of a payload (the bytes between the count and the checksum).
[[nodiscard]] std::uint16_t checksum(std::span<const std::uint8_t> payload);

// FA FB N payload checksum. Precondition-free: a payload that is empty or longer than
// kMaxPayload is an error (kInvalidInput / kTooLarge).
[[nodiscard]] Result<std::vector<std::uint8_t>> encode_frame(std::span<const std::uint8_t> payload);
[[nodiscard]] Result<std::vector<std::uint8_t>> encode_packet(const Packet& packet);

// Exactly one whole frame (no leading or trailing bytes).
[[nodiscard]] Result<Packet> decode_frame(std::span<const std::uint8_t> frame);

// Accepts bytes in arbitrary chunks; yields packets, or errors for frames it rejected and skipped.
// Bytes before a header are dropped silently (counted). After a rejected frame only its first
// header byte is dropped, so a real frame that started inside the bad one is still found.
// Memory is bounded: at most kMaxFrame bytes are held beyond the last call to feed().
class StreamDecoder {
 public:
  struct Stats {
    std::uint64_t packets = 0;
    std::uint64_t bad_checksum = 0;
    std::uint64_t bad_count = 0;
    std::uint64_t skipped_bytes = 0;   // garbage outside frames
  };

  void feed(std::span<const std::uint8_t> bytes);
  // nullopt: no complete frame yet. An error: one frame was rejected (kInvalidInput); call again.
  [[nodiscard]] std::optional<Result<Packet>> next();
  void reset();

  [[nodiscard]] const Stats& stats() const { return stats_; }
  [[nodiscard]] std::size_t buffered() const { return buffer_.size() - start_; }

 private:
  void compact();

  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;   // first unconsumed byte
  Stats stats_;
};

// Little-endian readers over a packet's data, for the packet parsers. Each read fails with
// kInvalidInput naming `what` when the data is too short.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> data) : data_(data) {}
  [[nodiscard]] Result<std::uint8_t> u8(const char* what);
  [[nodiscard]] Result<std::int8_t> s8(const char* what);
  [[nodiscard]] Result<std::uint16_t> u16(const char* what);
  [[nodiscard]] Result<std::int16_t> s16(const char* what);
  // A NUL-terminated string (robot->client packets); a missing NUL takes the rest.
  [[nodiscard]] Result<std::string> cstr(const char* what);
  [[nodiscard]] std::size_t remaining() const { return data_.size() - pos_; }
  [[nodiscard]] std::size_t position() const { return pos_; }

 private:
  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
};

// Little-endian writers, for encoders.
void put_u8(std::vector<std::uint8_t>& out, std::uint8_t v);
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v);
void put_s16(std::vector<std::uint8_t>& out, std::int16_t v);
void put_cstr(std::vector<std::uint8_t>& out, std::string_view s);

}  // namespace cadre::arcos
