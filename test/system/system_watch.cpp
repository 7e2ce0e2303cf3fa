// cadre-system-watch: a pure DDS reader for the system tests. It announces nothing and writes
// nothing; it prints one line per sample of cadre/replicas and cadre/acks it takes (stdout, one
// line each, flushed), so a test can follow the Raft cluster from outside, also from inside a
// network namespace:
//   T status replica=r1 pub=P term=3 primary=1 leader=r1 applied=12 commit=12 state=HEX senders=HEX
//   T status-gone replica=r1 pub=P          (the writer of that status died or left)
//   T ack source=bridge/laptop inc=I applied=7 term=3 replica=r1 rejected=0
// T is steady_clock in ms (the same clock for every process on the host, namespaces included);
// P is the status writer's publication handle (a restarted replica has a new one).
// Usage: cadre-system-watch --domain D   (the Cyclone config comes from CYCLONEDDS_URI)
// Exit codes: 0 stopped by SIGTERM/SIGINT, 1 DDS failure, 2 bad flags.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/reorg/dds/mapping.hpp"

namespace {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::int64_t now_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(steady_clock::now().time_since_epoch()).count();
}

void say(const std::string& line) {
  std::fputs(fmt::format("{} {}\n", now_ms(), line).c_str(), stdout);
  std::fflush(stdout);
}

int run(std::uint32_t domain) {
  cd::ParticipantOptions po;
  po.name = "cadre-system-watch";
  po.user_data = "watch";
  auto pp = cd::Participant::create(domain, po);
  if (!pp) {
    fmt::print(stderr, "cadre-system-watch: {}\n", pp.error().message);
    return 1;
  }
  auto replicas_topic =
      cd::Topic<cadre_ReplicaStatus>::create(*pp, cd::kReplicasTopic, cadre_ReplicaStatus_desc, cd::profiles::state_topic());
  auto acks_topic = cd::Topic<cadre_Ack>::create(*pp, cd::kAcksTopic, cadre_Ack_desc, cd::profiles::owned_topic());
  if (!replicas_topic || !acks_topic) {
    fmt::print(stderr, "cadre-system-watch: topics: {}\n",
               !replicas_topic ? replicas_topic.error().message : acks_topic.error().message);
    return 1;
  }
  auto replicas = cd::Reader<cadre_ReplicaStatus>::create(*pp, *replicas_topic);
  auto acks = cd::Reader<cadre_Ack>::create(*pp, *acks_topic);
  auto ws = cd::Waitset::create(*pp);
  if (!replicas || !acks || !ws) {
    fmt::print(stderr, "cadre-system-watch: readers or waitset could not be made\n");
    return 1;
  }
  auto rc1 = cd::ReadCondition::create(replicas->handle());
  auto rc2 = cd::ReadCondition::create(acks->handle());
  if (!rc1 || !rc2 || !ws->attach(rc1->handle(), 1) || !ws->attach(rc2->handle(), 2)) {
    fmt::print(stderr, "cadre-system-watch: read conditions could not be attached\n");
    return 1;
  }
  say("ready");
  while (!g_stop.load()) {
    auto fired = ws->wait(std::chrono::milliseconds{100});
    if (!fired) {
      fmt::print(stderr, "cadre-system-watch: {}\n", fired.error().message);
      return 1;
    }
    auto st = replicas->for_each_taken([&](auto s) {
      const char* id = s->replica_id != nullptr ? s->replica_id : "";
      if (!s.valid()) {
        if (s.instance_state() != cd::InstanceState::kAlive) {
          say(fmt::format("status-gone replica={} pub={}", id, s.publication_handle()));
        }
        return;
      }
      auto m = wire::from_wire(s.data());
      if (!m) {
        say(fmt::format("status-bad replica={} why={}", id, m.error().message));
        return;
      }
      say(fmt::format("status replica={} pub={} term={} primary={} leader={} applied={} commit={} state={:016x} "
                      "senders={:016x}",
                      m->replica.value(), s.publication_handle(), m->epoch, m->primary ? 1 : 0,
                      m->leader.value().empty() ? "-" : m->leader.value(), m->last_index, m->commit_index,
                      m->state_digest, m->applied_digest));
    });
    auto ak = acks->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) {
        say(fmt::format("ack-bad why={}", m.error().message));
        return;
      }
      say(fmt::format("ack source={} inc={} applied={} term={} replica={} rejected={}", m->source.value(),
                      m->incarnation, m->applied, m->epoch, m->replica.value(), m->rejected_seq));
    });
    if (!st || !ak) {
      fmt::print(stderr, "cadre-system-watch: take: {}\n", !st ? st.error().message : ak.error().message);
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<std::uint32_t> domain;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--domain" && i + 1 < argc) {
      char* end = nullptr;
      const unsigned long v = std::strtoul(argv[++i], &end, 10);
      if (end == nullptr || *end != '\0' || v > 232) break;
      domain = static_cast<std::uint32_t>(v);
    } else {
      domain.reset();
      break;
    }
  }
  if (!domain) {
    std::fputs("usage: cadre-system-watch --domain D (0..232)\n", stderr);
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  return run(*domain);
}
