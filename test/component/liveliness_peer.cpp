// A writer in another process, for the component tests (the test forks and execs it, then
// kills, stops or continues it).
//
//   liveliness_peer agent <domain> <topic> <id> <lease_ms> <assert_ms> <write_ms> [no-user-data]
//     AgentState writer, MANUAL_BY_PARTICIPANT lease, autodispose off; writes its state once
//     (key = id), then asserts the participant's liveliness every assert_ms and, if write_ms > 0,
//     writes its state again (heartbeat + 1) every write_ms, as a bridge does.
//   liveliness_peer owner <domain> <topic> <id> <strength> <write_ms>
//     Assignment writer on an EXCLUSIVE topic with that strength (AUTOMATIC liveliness, 500 ms
//     lease: long enough not to lapse on a loaded machine); writes goal 1 (agent_id = id)
//     every write_ms.
//
// CYCLONEDDS_URI comes from the test (the loopback config). Exits by itself after 60 s, and
// when its parent dies.
#include <sys/prctl.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <thread>

#include "cadre/agents.h"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/sample.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/goals.h"

namespace {

using namespace std::chrono_literals;
using cadre::dds::Participant;

constexpr auto kMaxLifetime = 60s;

int die(const std::string& what) {
  std::fprintf(stderr, "liveliness_peer: %s\n", what.c_str());
  return 1;
}

std::uint32_t to_u32(const char* s) { return static_cast<std::uint32_t>(std::strtoul(s, nullptr, 10)); }

int run_agent(std::uint32_t domain, const std::string& topic_name, const std::string& id,
              std::chrono::milliseconds lease, std::chrono::milliseconds assert_period,
              std::chrono::milliseconds write_period, bool with_user_data) {
  // A long participant lease: a SIGSTOPped peer must lose only its writer's liveliness, not
  // its whole participant, so that SIGCONT brings the same writer back.
  cadre::dds::ParticipantOptions options;
  options.name = id;
  options.lease = std::chrono::seconds{10};
  auto pp = Participant::create(domain, options);
  if (!pp) return die(pp.error().message);
  auto topic = cadre::dds::Topic<cadre_AgentState>::create(*pp, topic_name, cadre_AgentState_desc,
                                                           cadre::dds::profiles::state_topic());
  if (!topic) return die(topic.error().message);
  // Without user_data the reader can learn the id only from the sample's key.
  const cadre::dds::Qos qos =
      with_user_data ? cadre::dds::profiles::liveliness_writer(id, lease)
                     : cadre::dds::Qos{}.liveliness(cadre::dds::LivelinessKind::kManualByParticipant, lease).autodispose(false);
  auto writer = cadre::dds::Writer<cadre_AgentState>::create(*pp, *topic, qos);
  if (!writer) return die(writer.error().message);

  cadre::dds::OwnedSample<cadre_AgentState> s{cadre_AgentState_desc};
  s->agent_id = dds_string_dup(id.c_str());
  s->status = cadre_AGENT_STATUS_READY;
  if (auto r = writer->write(*s); !r) return die(r.error().message);

  const auto start = std::chrono::steady_clock::now();
  auto next_write = start + write_period;
  while (std::chrono::steady_clock::now() < start + kMaxLifetime) {
    if (auto r = pp->assert_liveliness(); !r) return die(r.error().message);
    if (write_period.count() > 0 && std::chrono::steady_clock::now() >= next_write) {
      ++s->heartbeat;
      if (auto r = writer->write(*s); !r) return die(r.error().message);
      next_write += write_period;
    }
    std::this_thread::sleep_for(assert_period);
  }
  return 0;
}

int run_owner(std::uint32_t domain, const std::string& topic_name, const std::string& id, std::int32_t strength,
              std::chrono::milliseconds period) {
  cadre::dds::ParticipantOptions options;
  options.name = id;
  auto pp = Participant::create(domain, options);
  if (!pp) return die(pp.error().message);
  auto topic = cadre::dds::Topic<cadre_Assignment>::create(*pp, topic_name, cadre_Assignment_desc,
                                                           cadre::dds::profiles::owned_topic());
  if (!topic) return die(topic.error().message);
  auto qos = cadre::dds::profiles::replica_writer(id, strength)
                 .liveliness(cadre::dds::LivelinessKind::kAutomatic, 500ms);
  auto writer = cadre::dds::Writer<cadre_Assignment>::create(*pp, *topic, qos);
  if (!writer) return die(writer.error().message);

  cadre::dds::OwnedSample<cadre_Assignment> s{cadre_Assignment_desc};
  s->goal_id = 1;
  s->epoch = 1;
  s->agent_id = dds_string_dup(id.c_str());
  s->role_id = dds_string_dup("R");
  s->goal_class = dds_string_dup("G");
  const auto end = std::chrono::steady_clock::now() + kMaxLifetime;
  while (std::chrono::steady_clock::now() < end) {
    ++s->potential;  // a counter, so every sample differs
    if (auto r = writer->write(*s); !r) return die(r.error().message);
    std::this_thread::sleep_for(period);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  const std::string_view mode = argc > 1 ? argv[1] : "";
  if (mode == "agent" && (argc == 8 || argc == 9)) {
    const bool with_user_data = argc == 8;
    return run_agent(to_u32(argv[2]), argv[3], argv[4], std::chrono::milliseconds{to_u32(argv[5])},
                     std::chrono::milliseconds{to_u32(argv[6])}, std::chrono::milliseconds{to_u32(argv[7])},
                     with_user_data);
  }
  if (mode == "owner" && argc == 7) {
    return run_owner(to_u32(argv[2]), argv[3], argv[4], static_cast<std::int32_t>(to_u32(argv[5])),
                     std::chrono::milliseconds{to_u32(argv[6])});
  }
  std::fprintf(stderr,
               "usage: liveliness_peer agent <domain> <topic> <id> <lease_ms> <assert_ms> <write_ms> [no-user-data]\n"
               "       liveliness_peer owner <domain> <topic> <id> <strength> <write_ms>\n");
  return 2;
}
