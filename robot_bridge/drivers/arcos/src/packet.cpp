#include "cadre/arcos/packet.hpp"

#include <algorithm>

namespace cadre::arcos {

std::uint16_t checksum(std::span<const std::uint8_t> payload) {
  std::uint32_t sum = 0;
  std::size_t i = 0;
  for (; i + 1 < payload.size(); i += 2) {
    sum += (static_cast<std::uint32_t>(payload[i]) << 8) | payload[i + 1];
    sum &= 0xFFFFu;
  }
  if (i < payload.size()) sum ^= payload[i];
  return static_cast<std::uint16_t>(sum);
}

Result<std::vector<std::uint8_t>> encode_frame(std::span<const std::uint8_t> payload) {
  if (payload.empty()) return fail(ErrorCode::kInvalidInput, "arcos: empty payload");
  if (payload.size() > kMaxPayload) {
    return fail(ErrorCode::kTooLarge, "arcos: payload of {} bytes exceeds {}", payload.size(), kMaxPayload);
  }
  std::vector<std::uint8_t> out;
  out.reserve(payload.size() + 5);
  out.push_back(kHeader1);
  out.push_back(kHeader2);
  out.push_back(static_cast<std::uint8_t>(payload.size() + 2));
  out.insert(out.end(), payload.begin(), payload.end());
  const std::uint16_t cs = checksum(payload);
  out.push_back(static_cast<std::uint8_t>(cs >> 8));
  out.push_back(static_cast<std::uint8_t>(cs & 0xFF));
  return out;
}

Result<std::vector<std::uint8_t>> encode_packet(const Packet& packet) {
  std::vector<std::uint8_t> payload;
  payload.reserve(packet.data.size() + 1);
  payload.push_back(packet.type);
  payload.insert(payload.end(), packet.data.begin(), packet.data.end());
  return encode_frame(payload);
}

namespace {

enum class FrameCheck { kOk, kNeedMore, kBadCount, kBadChecksum };

// Examines a frame that starts at bytes[0] (a header). On kOk, `len` is the frame's length.
FrameCheck check_frame(std::span<const std::uint8_t> bytes, std::size_t& len, std::size_t& count,
                       std::uint16_t& got, std::uint16_t& want) {
  if (bytes.size() < 3) return FrameCheck::kNeedMore;
  count = bytes[2];   // unsigned: CONFIG replies have 0x89
  if (count < kMinCount || count > kMaxCount) return FrameCheck::kBadCount;
  len = 3 + count;
  if (bytes.size() < len) return FrameCheck::kNeedMore;
  const auto payload = bytes.subspan(3, count - 2);
  want = checksum(payload);
  got = static_cast<std::uint16_t>((bytes[len - 2] << 8) | bytes[len - 1]);
  return got == want ? FrameCheck::kOk : FrameCheck::kBadChecksum;
}

Packet to_packet(std::span<const std::uint8_t> frame) {
  Packet p;
  p.type = frame[3];
  p.data.assign(frame.begin() + 4, frame.end() - 2);
  return p;
}

}  // namespace

Result<Packet> decode_frame(std::span<const std::uint8_t> frame) {
  if (frame.size() < 2 || frame[0] != kHeader1 || frame[1] != kHeader2) {
    return fail(ErrorCode::kInvalidInput, "arcos: frame does not start with FA FB");
  }
  std::size_t len = 0, count = 0;
  std::uint16_t got = 0, want = 0;
  switch (check_frame(frame, len, count, got, want)) {
    case FrameCheck::kNeedMore:
      return fail(ErrorCode::kInvalidInput, "arcos: truncated frame ({} bytes)", frame.size());
    case FrameCheck::kBadCount:
      return fail(ErrorCode::kInvalidInput, "arcos: byte count {} outside [{}, {}]", count, kMinCount, kMaxCount);
    case FrameCheck::kBadChecksum:
      return fail(ErrorCode::kInvalidInput, "arcos: bad checksum {:04X}, expected {:04X}", got, want);
    case FrameCheck::kOk: break;
  }
  if (len != frame.size()) {
    return fail(ErrorCode::kInvalidInput, "arcos: {} bytes after a {}-byte frame", frame.size() - len, len);
  }
  return to_packet(frame);
}

void StreamDecoder::feed(std::span<const std::uint8_t> bytes) {
  compact();
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void StreamDecoder::compact() {
  if (start_ == 0) return;
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
  start_ = 0;
}

void StreamDecoder::reset() {
  buffer_.clear();
  start_ = 0;
}

std::optional<Result<Packet>> StreamDecoder::next() {
  while (true) {
    const std::span<const std::uint8_t> rest(buffer_.data() + start_, buffer_.size() - start_);
    // Find a header; drop what precedes it (keep a lone trailing FA: it may start one).
    std::size_t h = 0;
    while (h < rest.size() && !(rest[h] == kHeader1 && (h + 1 == rest.size() || rest[h + 1] == kHeader2))) ++h;
    stats_.skipped_bytes += h;
    start_ += h;
    const auto frame = rest.subspan(h);
    if (frame.size() < 2) {
      if (frame.empty()) reset();
      return std::nullopt;
    }
    std::size_t len = 0, count = 0;
    std::uint16_t got = 0, want = 0;
    switch (check_frame(frame, len, count, got, want)) {
      case FrameCheck::kNeedMore: return std::nullopt;
      case FrameCheck::kBadCount:
        ++stats_.bad_count;
        start_ += 1;
        return std::optional<Result<Packet>>(
            fail(ErrorCode::kInvalidInput, "arcos: byte count {} outside [{}, {}]; resyncing", count, kMinCount, kMaxCount));
      case FrameCheck::kBadChecksum:
        ++stats_.bad_checksum;
        start_ += 1;
        return std::optional<Result<Packet>>(fail(ErrorCode::kInvalidInput,
            "arcos: bad checksum {:04X} (expected {:04X}) on a type 0x{:02X} frame; resyncing", got, want, frame[3]));
      case FrameCheck::kOk: {
        Packet p = to_packet(frame.first(len));
        start_ += len;
        ++stats_.packets;
        return std::optional<Result<Packet>>(std::move(p));
      }
    }
  }
}

Result<std::uint8_t> ByteReader::u8(const char* what) {
  if (remaining() < 1) return fail(ErrorCode::kInvalidInput, "arcos: packet ends before {} (offset {})", what, pos_);
  return data_[pos_++];
}

Result<std::int8_t> ByteReader::s8(const char* what) {
  auto v = u8(what);
  if (!v) return std::unexpected(v.error());
  return static_cast<std::int8_t>(*v);
}

Result<std::uint16_t> ByteReader::u16(const char* what) {
  if (remaining() < 2) return fail(ErrorCode::kInvalidInput, "arcos: packet ends before {} (offset {})", what, pos_);
  const auto v = static_cast<std::uint16_t>(data_[pos_] | (data_[pos_ + 1] << 8));
  pos_ += 2;
  return v;
}

Result<std::int16_t> ByteReader::s16(const char* what) {
  auto v = u16(what);
  if (!v) return std::unexpected(v.error());
  return static_cast<std::int16_t>(*v);
}

Result<std::string> ByteReader::cstr(const char* what) {
  if (remaining() < 1) return fail(ErrorCode::kInvalidInput, "arcos: packet ends before {} (offset {})", what, pos_);
  std::string s;
  while (pos_ < data_.size() && data_[pos_] != 0) s.push_back(static_cast<char>(data_[pos_++]));
  if (pos_ < data_.size()) ++pos_;   // the NUL
  return s;
}

void put_u8(std::vector<std::uint8_t>& out, std::uint8_t v) { out.push_back(v); }
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_s16(std::vector<std::uint8_t>& out, std::int16_t v) { put_u16(out, static_cast<std::uint16_t>(v)); }
void put_cstr(std::vector<std::uint8_t>& out, std::string_view s) {
  out.insert(out.end(), s.begin(), s.end());
  out.push_back(0);
}

}  // namespace cadre::arcos
