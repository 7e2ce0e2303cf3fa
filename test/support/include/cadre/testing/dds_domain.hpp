// DDS isolation for tests: the loopback-only config and a domain id of this process's own.
//
//   TEST(Agents, RoundTrip) {
//     const std::uint32_t domain = cadre::testing::unique_domain_id();   // also sets CYCLONEDDS_URI
//     auto pp = cadre::dds::Participant::create(domain);
//     auto topic = ...create(*pp, cadre::testing::unique_topic_name("agents"), ...);
//
// unique_domain_id() points CYCLONEDDS_URI at config/cyclonedds/loopback.xml (lo only, no
// multicast) before it returns, so call it before the first participant of the process. The id
// is 1 + (pid + 37 * n) mod 230 for the n-th call in this process: processes that run at the
// same time (ctest -j, gtest_discover_tests runs one process per test) differ unless their pids
// differ by a multiple of 230; unique_topic_name() adds the pid too, so a collision costs only
// discovery traffic, never a wrong sample. Ids stay <= 230 so every port (7400 + 250 * id + ...)
// fits in 16 bits. A child process gets the id on its command line and inherits CYCLONEDDS_URI.
// Needs CADRE_SOURCE_DIR (cadre_add_test defines it). Thread-safety: call from one thread.
#pragma once

#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#ifndef CADRE_SOURCE_DIR
#error "dds_domain.hpp needs CADRE_SOURCE_DIR (defined by cadre_add_test)"
#endif

namespace cadre::testing {

inline constexpr std::uint32_t kMaxTestDomainId = 230;

[[nodiscard]] inline std::string loopback_config_path() {
  return std::string{CADRE_SOURCE_DIR} + "/config/cyclonedds/loopback.xml";
}

// Sets CYCLONEDDS_URI to the loopback config (overriding whatever the environment had).
inline void use_loopback_config() {
  const std::string uri = "file://" + loopback_config_path();
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
}

[[nodiscard]] inline std::uint32_t unique_domain_id() {
  static std::atomic<std::uint32_t> calls{0};
  use_loopback_config();
  const auto pid = static_cast<std::uint32_t>(::getpid());
  const std::uint32_t n = calls.fetch_add(1);
  return 1 + (pid + 37 * n) % kMaxTestDomainId;
}

// "<base>_<pid>_<n>": a topic name no other process uses.
[[nodiscard]] inline std::string unique_topic_name(std::string_view base) {
  static std::atomic<std::uint32_t> calls{0};
  return std::string{base} + "_" + std::to_string(::getpid()) + "_" + std::to_string(calls.fetch_add(1));
}

}  // namespace cadre::testing
