// Reader<T>: a typed, move-only DataReader of the generated C type T, and Loan<T>: samples
// taken (or read) on loan from it, returned to the reader when the Loan goes away.
//
//   auto rd = Reader<cadre_AgentState>::create(pp, topic);
//   auto loan = rd->take();                     // Result<Loan<T>>; at most 64 samples by default
//   for (SampleRef<cadre_AgentState> s : *loan) {
//     if (s.valid()) use(s.data());             // data and info
//     else if (s.instance_state() == InstanceState::kDisposed) gone(s->agent_id);  // key only
//   }                                           // ~Loan: dds_return_loan, always
//
// A Loan must not outlive its Reader (its samples are the reader's memory). While one Loan is
// out, another take() still works (Cyclone then allocates a separate buffer).
// At most kMaxBatch samples per call. The pointer array of every Loan has kMaxBatch entries
// because Cyclone 0.10 fills as many pointers as the largest batch the reader's cached loan
// buffer ever had, not as many as the call asks for (dds_read.c, `m_loan_size >= maxs`): a
// smaller array after a larger take would overflow.
// Thread-safety: take/read are thread-safe in Cyclone; a Loan belongs to one thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <dds/dds.h>

#include "cadre/common/error.hpp"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/error.hpp"
#include "cadre/dds/qos.hpp"
#include "cadre/dds/sample.hpp"

namespace cadre::dds {

inline constexpr std::size_t kMaxBatch = 256;

namespace detail {
[[nodiscard]] Result<Entity> create_reader(dds_entity_t participant, dds_entity_t topic, const Qos& qos,
                                           std::string_view topic_name);
[[nodiscard]] Result<std::uint32_t> matched_writers(dds_entity_t reader, std::string_view topic_name);
[[nodiscard]] Result<std::vector<dds_instance_handle_t>> matched_publications(dds_entity_t reader,
                                                                             std::string_view topic_name);
// dds_take/dds_read (take = true/false) with `mask` into a loan; returns the sample count.
[[nodiscard]] Result<std::size_t> take_loan(dds_entity_t reader_or_condition, bool take, std::uint32_t mask,
                                            std::vector<void*>& buffers, std::vector<dds_sample_info_t>& infos,
                                            std::string_view topic_name);
void return_loan(dds_entity_t reader_or_condition, std::vector<void*>& buffers, std::size_t count) noexcept;
}  // namespace detail

template <typename T>
class Loan {
 public:
  class iterator {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = SampleRef<T>;
    using difference_type = std::ptrdiff_t;
    using pointer = void;
    using reference = SampleRef<T>;
    iterator() = default;
    iterator(const Loan* loan, std::size_t i) : loan_(loan), i_(i) {}
    SampleRef<T> operator*() const { return (*loan_)[i_]; }
    iterator& operator++() { ++i_; return *this; }
    iterator operator++(int) { iterator old = *this; ++i_; return old; }
    bool operator==(const iterator& o) const { return i_ == o.i_; }

   private:
    const Loan* loan_ = nullptr;
    std::size_t i_ = 0;
  };

  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  Loan(Loan&& o) noexcept
      : source_(o.source_), buffers_(std::move(o.buffers_)), infos_(std::move(o.infos_)),
        count_(std::exchange(o.count_, 0)) {}
  Loan& operator=(Loan&& o) noexcept {
    if (this != &o) {
      give_back();
      source_ = o.source_;
      buffers_ = std::move(o.buffers_);
      infos_ = std::move(o.infos_);
      count_ = std::exchange(o.count_, 0);
    }
    return *this;
  }
  ~Loan() { give_back(); }

  [[nodiscard]] std::size_t size() const noexcept { return count_; }
  [[nodiscard]] bool empty() const noexcept { return count_ == 0; }
  [[nodiscard]] SampleRef<T> operator[](std::size_t i) const noexcept {
    return SampleRef<T>{*static_cast<const T*>(buffers_[i]), infos_[i]};
  }
  [[nodiscard]] iterator begin() const noexcept { return iterator{this, 0}; }
  [[nodiscard]] iterator end() const noexcept { return iterator{this, count_}; }
  // Returns the samples to the reader now (the destructor does it otherwise).
  void give_back() noexcept {
    if (count_ > 0) detail::return_loan(source_, buffers_, count_);
    count_ = 0;
  }

 private:
  template <typename U>
  friend class Reader;
  Loan(dds_entity_t source, std::size_t max) : source_(source), buffers_(kMaxBatch, nullptr), infos_(max) {}
  dds_entity_t source_ = 0;
  std::vector<void*> buffers_;
  std::vector<dds_sample_info_t> infos_;
  std::size_t count_ = 0;
};

template <typename T>
class Reader {
 public:
  static constexpr std::size_t kDefaultBatch = 64;

  [[nodiscard]] static Result<Reader> create(const Participant& participant, const Topic<T>& topic,
                                             const Qos& qos = Qos{}) {
    auto e = detail::create_reader(participant.handle(), topic.handle(), qos, topic.name());
    if (!e) return std::unexpected(std::move(e.error()));
    return Reader{std::move(*e), topic.name()};
  }

  // Takes (removes) up to max_samples samples matching `mask` (any state by default).
  [[nodiscard]] Result<Loan<T>> take(std::size_t max_samples = kDefaultBatch,
                                     std::uint32_t mask = DDS_ANY_STATE) const {
    return loan_from(entity_.get(), true, max_samples, mask);
  }
  // Takes until the reader is empty, calling fn(SampleRef<T>) for every sample (valid or not);
  // returns the first take error. The one drain loop every program's main loop uses.
  template <typename Fn>
  [[nodiscard]] Result<void> for_each_taken(Fn&& fn) const {
    while (true) {
      auto loan = take();
      if (!loan) return std::unexpected(std::move(loan.error()));
      if (loan->empty()) return {};
      for (auto s : *loan) fn(s);
    }
  }
  // Reads (leaves in the cache, marks read) up to max_samples samples matching `mask`.
  [[nodiscard]] Result<Loan<T>> read(std::size_t max_samples = kDefaultBatch,
                                     std::uint32_t mask = DDS_ANY_STATE) const {
    return loan_from(entity_.get(), false, max_samples, mask);
  }
  // Takes through a read condition of this reader (only the samples its mask selects).
  [[nodiscard]] Result<Loan<T>> take_from(dds_entity_t read_condition, std::size_t max_samples = kDefaultBatch) const {
    return loan_from(read_condition, true, max_samples, 0);
  }

  [[nodiscard]] Result<std::uint32_t> matched_writers() const {
    return detail::matched_writers(entity_.get(), topic_name_);
  }
  [[nodiscard]] Result<std::vector<dds_instance_handle_t>> matched_publications() const {
    return detail::matched_publications(entity_.get(), topic_name_);
  }

  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }
  [[nodiscard]] const std::string& topic_name() const noexcept { return topic_name_; }
  [[nodiscard]] Result<void> reset() { return entity_.reset(); }

 private:
  Reader(Entity e, std::string topic_name) : entity_(std::move(e)), topic_name_(std::move(topic_name)) {}
  [[nodiscard]] Result<Loan<T>> loan_from(dds_entity_t source, bool take, std::size_t max,
                                          std::uint32_t mask) const {
    if (max == 0) max = 1;
    if (max > kMaxBatch) max = kMaxBatch;
    Loan<T> loan{source, max};
    auto n = detail::take_loan(source, take, mask, loan.buffers_, loan.infos_, topic_name_);
    if (!n) return std::unexpected(std::move(n.error()));
    loan.count_ = *n;
    return loan;
  }
  Entity entity_;
  std::string topic_name_;
};

}  // namespace cadre::dds
