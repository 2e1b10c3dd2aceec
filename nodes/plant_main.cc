// mimic-plant: DB in MuJoCo 2.2 under a 420 Hz PD law, driven by mimic/joint_command (DESIGN
// sections 1, 4, 7, 8).
#include <cstdio>
#include <memory>
#include <optional>

#include "core/kinematics/kinematic_model.h"
#include "nodes/plant_node.h"
#include "nodes/realtime.h"
#include "nodes/node_runner.h"

int main(int argc, char** argv) {
  using namespace mimic;
  using namespace mimic::nodes;
  const std::string name = "mimic-plant";
  PlantNodeConfig config;
  Flags flags(name,
              "Simulates DB (sim/db/db.urdf, pelvis fixed) in MuJoCo 2.2 under a 420 Hz PD law on absolute\n"
              "deadlines, tracking mimic/joint_command; publishes mimic/plant_state and, for every joint command\n"
              "applied, a mimic/latency record with all its stage stamps.");
  AddNodeFlags(flags, config.node, name);
  flags.Int("substeps", &config.plant.pd.substeps, "physics steps per 420 Hz tick", 1, 64);
  flags.Bool("self-collisions", &config.plant.pd.self_collisions, "contacts between DB's own links");
  flags.Int("state-every", &config.state_every, "publish mimic/plant_state every N ticks", 1, 420);
  flags.Double("hold-timeout", &config.plant.hold_timeout, "s without a command before reporting 'holding'", 0.001,
               10.0);
  flags.Int("rt-priority", &config.rt_priority, "SCHED_FIFO priority of the PD loop, 0 for the normal scheduler", 0,
            99);
  double spin_us = static_cast<double>(config.spin_ns) * 1e-3;
  flags.Double("pd-spin-us", &spin_us,
               "us before each PD deadline the loop polls the clock instead of sleeping (hides timer wake-up "
               "latency; costs that CPU time per tick); 0: sleep only",
               0, 2000);
  double lag_ms = config.plant.playout.lag * 1e3, blend_ms = config.plant.playout.blend * 1e3;
  flags.Double("playout-lag-ms", &lag_ms, "playout: motion time the reference trails a command at its arrival (0: "
               "none; between commands the reference extrapolates)", 0, 100);
  flags.Double("playout-blend-ms", &blend_ms,
               "playout: time over which the correction a new command brings is blended in (smoother when longer)",
               1, 1000);
  int cpu_latency_us = 0;
  flags.Int("cpu-latency-us", &cpu_latency_us,
            "while running, ask the kernel (/dev/cpu_dma_latency) to keep CPUs out of idle states slower than "
            "this to leave: 0 makes idle CPUs poll instead of halting, which on a virtual machine removes the "
            "hypervisor's wake-up delay from every hand-over of the pipeline (idle CPUs then spin); -1: no request",
            -1, 100000);
  int dds_rt_priority = 0;
  flags.Int("dds-rt-priority", &dds_rt_priority,
            "SCHED_FIFO priority of the DDS threads (the command receive stamps plant_receive_ns) and the "
            "publishing thread, below the PD loop's; 0 for the normal scheduler",
            0, 99);
  if (!ParseNodeFlags(flags, argc, argv, name)) return 0;
  config.spin_ns = static_cast<int64_t>(spin_us * 1e3);
  config.plant.playout.lag = lag_ms * 1e-3;
  config.plant.playout.blend = blend_ms * 1e-3;

  std::optional<KinematicModel> db;             // outlive the node, which refers to the model
  std::optional<CpuLatencyRequest> cpu_latency;  // held while the node runs
  return RunNode(name, [&] {
    db.emplace(KinematicModel::Db());
    cpu_latency.emplace(cpu_latency_us);
    if (!cpu_latency->error().empty()) {
      std::fprintf(stderr, "%s: no CPU wake-up latency request (%s)\n", name.c_str(), cpu_latency->error().c_str());
    } else if (cpu_latency->active()) {
      std::printf("%s: CPU wake-up latency %d us requested\n", name.c_str(), cpu_latency_us);
    }
    // before the participant: its receive threads inherit the policy
    if (const std::string rt = EnterRealtime(dds_rt_priority); !rt.empty()) {
      std::fprintf(stderr, "%s: the DDS threads run at normal priority (%s)\n", name.c_str(), rt.c_str());
    }
    return std::make_unique<PlantNode>(*db, config);
  });
}
