// cadre-sim-load: connects what a team of bridges would connect to a running cadre-sim (a
// BaseDriver per base, a PayloadBus per CAN socket, a camera client per camera), drives every
// base in slow circles, samples the trace detectors, decodes every frame, for --seconds; then
// prints one JSON line: per-robot counts and this process's CPU time. For measuring cadre-sim.
#include <sys/resource.h>

#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/sim_client/sim_client.hpp"
#include "cadre/sim_world/world_spec.hpp"

int main(int argc, char** argv) {
  using namespace cadre;
  CLI::App app{"cadre-sim-load: one client per device of a world, against a running cadre-sim"};
  std::string world_file, run_dir = "/tmp/cadre-sim";
  int base_port = 8101;
  double seconds = 30.0;
  app.add_option("--world", world_file, "the world file cadre-sim runs")->required();
  app.add_option("--run-dir", run_dir, "cadre-sim's --run-dir")->capture_default_str();
  app.add_option("--base-port", base_port, "cadre-sim's --base-port")->capture_default_str();
  app.add_option("--seconds", seconds, "how long to run")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  auto spec = sim_world::load_world_file(world_file);
  if (!spec) {
    std::fprintf(stderr, "cadre-sim-load: %s\n", spec.error().message.c_str());
    return 2;
  }
  struct Client {
    std::string id;
    std::unique_ptr<arcos::BaseDriver> base;
    std::unique_ptr<can::FrameStream> stream;
    std::optional<can::PayloadBus> bus;
    std::unique_ptr<camera::FrameSource> camera;
    std::uint64_t frames = 0, traces = 0;
  };
  std::vector<Client> clients(spec->robots.size());
  const auto t0 = arcos::Clock::now();
  for (std::size_t i = 0; i < spec->robots.size(); ++i) {
    const auto& r = spec->robots[i];
    auto& c = clients[i];
    c.id = r.id;
    if (r.devices.base) {
      const std::string hp = fmt::format("127.0.0.1:{}", base_port + static_cast<int>(i));
      c.base = std::make_unique<arcos::BaseDriver>(arcos::DriverConfig{}, [hp]() -> Result<std::unique_ptr<arcos::Transport>> {
        auto t = arcos::open_tcp(hp);
        if (!t) return std::unexpected(t.error());
        return std::unique_ptr<arcos::Transport>(std::move(*t));
      });
      (void)c.base->connect(t0);
    }
    if (r.devices.trace_detector || r.devices.gripper) {
      auto s = sim_client::connect_sim_can(run_dir + "/" + r.id + ".can");
      if (!s) {
        std::fprintf(stderr, "cadre-sim-load: %s\n", s.error().message.c_str());
        return 1;
      }
      c.stream = std::move(*s);
      can::PayloadBusConfig bc;
      if (r.devices.trace_detector) bc.nodes.push_back({can::PayloadKind::kTraceDetector, can::kDefaultTraceDetectorNode});
      if (r.devices.gripper) bc.nodes.push_back({can::PayloadKind::kGripper, can::kDefaultGripperNode});
      auto bus = can::PayloadBus::create(*c.stream, bc);
      if (!bus) return 1;
      c.bus.emplace(std::move(*bus));
      (void)c.bus->start(t0);
    }
    if (r.devices.camera) {
      auto cam = sim_client::connect_sim_camera(run_dir + "/" + r.id + ".camera", {.timeout = std::chrono::milliseconds{0}});
      if (!cam) {
        std::fprintf(stderr, "cadre-sim-load: %s\n", cam.error().message.c_str());
        return 1;
      }
      c.camera = std::move(*cam);
    }
  }
  const auto end = t0 + std::chrono::duration_cast<arcos::Clock::duration>(std::chrono::duration<double>(seconds));
  auto next_sample = t0;
  for (auto now = t0; now < end; now = arcos::Clock::now()) {
    const bool sample = now >= next_sample;
    if (sample) next_sample = now + std::chrono::seconds{1};
    for (auto& c : clients) {
      if (c.base) {
        c.base->set_velocity(0.2, 0.1, now);
        c.base->step(now);
      }
      if (c.bus) {
        const auto u = c.bus->step(now);
        c.traces += u.traces.size();
        if (sample) (void)c.bus->request_sample(now);
      }
      if (c.camera) {
        if (auto f = c.camera->next(); f && f->has_value()) ++c.frames;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds{20});
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                     static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
  nlohmann::json j;
  j["seconds"] = seconds;
  j["client_cpu_s"] = cpu;
  auto rs = nlohmann::json::array();
  for (const auto& c : clients) {
    rs.push_back({{"id", c.id},
                  {"base_connected", c.base && c.base->state().connected},
                  {"sips", c.base ? c.base->state().sips : 0},
                  {"traces", c.traces},
                  {"frames", c.frames}});
  }
  j["robots"] = rs;
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
