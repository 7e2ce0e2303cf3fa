// Private: a FrameStream over any record-preserving fd (a CAN_RAW socket or a seqpacket socket).
#pragma once

#include <optional>
#include <string>

#include "cadre/can/frame_stream.hpp"
#include "posix.hpp"

namespace cadre::can::detail {

class FdFrameStream final : public FrameStream {
 public:
  // `user_filters` set: apply the CAN_RAW filter rules in user space (no kernel to do it).
  FdFrameStream(UniqueFd fd, std::string name, std::optional<StreamFilters> user_filters);

  [[nodiscard]] Result<void> send(const can_frame& frame) override;
  [[nodiscard]] Result<std::optional<can_frame>> receive(std::chrono::milliseconds timeout) override;
  [[nodiscard]] const std::string& name() const override { return name_; }

 private:
  [[nodiscard]] bool wanted(const can_frame& f) const;

  UniqueFd fd_;
  std::string name_;
  std::optional<StreamFilters> user_filters_;
};

}  // namespace cadre::can::detail
