// mimic-ik: the per-frame motion estimator (paper Section 6) on every mimic/markers frame; publishes
// mimic/body_pose. Frames that arrive while it solves are dropped (newest wins) and counted.
#include <memory>

#include "nodes/ik_node.h"
#include "nodes/node_runner.h"

int main(int argc, char** argv) {
  using namespace mimic;
  using namespace mimic::nodes;
  const std::string name = "mimic-ik";
  IkNodeConfig config;
  config.node.status_period = 2.0;
  std::string bounds = "human", solver = "tiny";
  Flags flags(name, "Estimates the performer's root pose and joint angles from every marker frame (warm-started "
                    "bounded least squares, paper Eq. 9-10) and publishes mimic/body_pose.");
  AddNodeFlags(flags, config.node, name);
  flags.String("model", &config.model, "performer model YAML (mimic-calibrate)");
  flags.String("bounds", &bounds, "joint-angle bounds of Eq. 10", {"human", "db"});
  flags.String("solver", &solver, "per-frame solver", {"tiny", "ceres"});
  flags.Bool("strobe-correction", &config.ik.strobe_correction, "correct each marker for its OPTOTRAK strobe instant");
  flags.Int("min-markers", &config.ik.min_markers, "frames with fewer valid markers are held", 3, 128);
  flags.Int("max-iterations", &config.ik.max_iterations, "solver iterations per frame", 2, 1000);
  flags.Double("singularity-damping", &config.ik.singularity_damping,
               "gain of the continuity prior near a gimbal lock (0: off): of near-equivalent solutions "
               "the one nearest the previous frame", 0, 100);
  flags.Double("singularity-release", &config.ik.singularity_release_time,
               "seconds over which the prior's hold fades after a joint leaves its lock (0: with the "
               "conditioning alone)", 0, 10);
  flags.Double("continuity-step", &config.ik.continuity_step,
               "random-walk prior: a joint step of this (rad) costs one marker off by the RMS residual (0: off)", 0,
               10);
  flags.Int("ownership-strength", &config.ownership_strength,
            "0: shared mimic/body_pose; N: exclusive, of strength N, for a hot standby (a second ik of lower "
            "strength; the limiter runs with --exclusive-poses and follows the strongest live one; poses are then "
            "numbered by the capture frame)",
            0, 1000000);
  flags.Int("rt-priority", &config.rt_priority, "SCHED_FIFO priority of the loop (0: normal scheduling)", 0, 99);
  if (!ParseNodeFlags(flags, argc, argv, name)) return 0;
  config.ik.bounds = bounds == "db" ? IkBounds::kDb : IkBounds::kHuman;
  config.ik.solver = solver == "ceres" ? IkSolver::kCeres : IkSolver::kTiny;
  if (!ValidateNodeConfig(config, name)) return 2;
  return RunNode(name, [&] { return std::make_unique<IkNode>(config); });
}
