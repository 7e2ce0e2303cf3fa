// Samples of generated C types: OwnedSample<T> (a sample cadre built and owns) and
// SampleRef<T> (a view of a sample loaned by a reader, with its sample info).
//
//   OwnedSample<cadre_AgentState> s{cadre_AgentState_desc};
//   s->agent_id = dds_string_dup("robot-17");       // strings and sequences: dds_alloc'ed
//   writer.write(*s);                                // freed with DDS_FREE_CONTENTS on destruction
//
// OwnedSample is move-only; the moved-from sample is empty (zeroed). The generated C types
// own their strings and sequence buffers through Cyclone's allocator (dds_alloc/dds_free), so
// everything put into an OwnedSample must come from dds_alloc / dds_string_dup.
// Thread-safety: plain values.
#pragma once

#include <cstdint>

#include <dds/dds.h>

namespace cadre::dds {

template <typename T>
class OwnedSample {
 public:
  explicit OwnedSample(const dds_topic_descriptor_t& desc) noexcept : desc_(&desc) {}
  OwnedSample(const OwnedSample&) = delete;
  OwnedSample& operator=(const OwnedSample&) = delete;
  OwnedSample(OwnedSample&& other) noexcept : value_(other.value_), desc_(other.desc_) { other.value_ = T{}; }
  OwnedSample& operator=(OwnedSample&& other) noexcept {
    if (this != &other) {
      free_contents();
      value_ = other.value_;
      desc_ = other.desc_;
      other.value_ = T{};
    }
    return *this;
  }
  ~OwnedSample() { free_contents(); }

  [[nodiscard]] T& operator*() noexcept { return value_; }
  [[nodiscard]] const T& operator*() const noexcept { return value_; }
  [[nodiscard]] T* operator->() noexcept { return &value_; }
  [[nodiscard]] const T* operator->() const noexcept { return &value_; }
  [[nodiscard]] const dds_topic_descriptor_t& descriptor() const noexcept { return *desc_; }

 private:
  void free_contents() noexcept { dds_sample_free(&value_, desc_, DDS_FREE_CONTENTS); }
  T value_{};
  const dds_topic_descriptor_t* desc_;
};

enum class InstanceState { kAlive, kDisposed, kNoWriters };

[[nodiscard]] constexpr InstanceState instance_state_of(dds_instance_state_t s) noexcept {
  switch (s) {
    case DDS_IST_ALIVE: return InstanceState::kAlive;
    case DDS_IST_NOT_ALIVE_DISPOSED: return InstanceState::kDisposed;
    case DDS_IST_NOT_ALIVE_NO_WRITERS: return InstanceState::kNoWriters;
  }
  return InstanceState::kNoWriters;
}

// One loaned sample. Valid while its Loan lives. For an invalid sample (valid() false: an
// instance-state change only, e.g. a dispose or the last writer gone) only the key fields of
// data() are meaningful.
template <typename T>
class SampleRef {
 public:
  SampleRef(const T& data, const dds_sample_info_t& info) noexcept : data_(&data), info_(&info) {}
  [[nodiscard]] const T& data() const noexcept { return *data_; }
  [[nodiscard]] const T* operator->() const noexcept { return data_; }
  [[nodiscard]] const dds_sample_info_t& info() const noexcept { return *info_; }
  [[nodiscard]] bool valid() const noexcept { return info_->valid_data; }
  [[nodiscard]] InstanceState instance_state() const noexcept { return instance_state_of(info_->instance_state); }
  // The writer's handle: the same value as LivelinessTracker events and matched publications.
  [[nodiscard]] dds_instance_handle_t publication_handle() const noexcept { return info_->publication_handle; }
  [[nodiscard]] dds_instance_handle_t instance_handle() const noexcept { return info_->instance_handle; }
  [[nodiscard]] dds_time_t source_timestamp() const noexcept { return info_->source_timestamp; }

 private:
  const T* data_;
  const dds_sample_info_t* info_;
};

}  // namespace cadre::dds
