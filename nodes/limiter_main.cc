// mimic-limiter: body poses in, DB joint commands inside DB's limits out (DESIGN sections 1, 9).
#include <algorithm>
#include <memory>
#include <optional>
#include <string>

#include "core/kinematics/kinematic_model.h"
#include "nodes/limiter_node.h"
#include "nodes/node_runner.h"

int main(int argc, char** argv) {
  using namespace mimic;
  using namespace mimic::nodes;
  const std::string name = "mimic-limiter";
  LimiterNodeConfig config;
  config.transitions = true;
  std::string wrists = "zero", eyes = "zero";
  Flags flags(name,
              "Maps mimic/body_pose to DB's 30 joints inside DB's position, velocity and acceleration limits and\n"
              "publishes mimic/joint_command; holds the last command while the upstream is silent and ramps back\n"
              "without a jump when it returns.");
  AddNodeFlags(flags, config.node, name);
  flags.Bool("exclusive-poses", &config.exclusive_poses,
             "take mimic/body_pose from the strongest live ik only (exclusive ownership: a hot standby; the iks "
             "run with --ownership-strength)");
  flags.Double("timeout", &config.limiter.timeout, "upstream silence before holding, s", 0.001, 10.0);
  flags.Double("hold-period", &config.limiter.hold_period, "s between held commands while holding", 0.001, 1.0);
  flags.String("wrists", &wrists, "wrist joints: held at 0, or taken from the pose", {"zero", "pose"});
  flags.String("eyes", &eyes, "eye joints: held at 0, or taken from the pose", {"zero", "pose"});
  flags.Bool("start-from-plant", &config.start_from_plant,
             "before the first pose, start from mimic/plant_state's reference");
  flags.Bool("transitions", &config.transitions,
             "reach the first pose, a pose after a hold, and a jump along a planned collision-free path\n"
             "(commands with status COMMAND_TRANSITION while it plays)");
  flags.Double("transition-after", &config.transition_after, "s without a pose after which the next is reached by a transition",
               0.01, 3600.0);
  flags.Double("transition-margin", &config.planner.margin, "m of clearance between DB's shapes on a transition", 0.0,
               0.1);
  flags.Double("preview", &config.limiter.preview,
               "s of look-ahead: the command is for the pose this long before the newest, made with the poses\n"
               "after it known (more faithful, this much later); 0 = live, no added delay", 0.0, 1.0);
  flags.Double("horizon", &config.limiter.horizon,
               "s over which the tracker plans its way around DB's limits (nearest the performer); 0 = the plain\n"
               "braking tracker, which passes a stream already inside DB's limits and braking envelope unchanged\n"
               "(mimic-feasible --from-rest --braking)", 0.0, 1.0);
  flags.Int("plan-iterations", &config.limiter.plan_iterations,
            "the tracker's Newton steps per joint and pose; 0 = the default (" +
                std::to_string(JointLimiter::kLiveIterations) + " live, " +
                std::to_string(JointLimiter::kPreviewIterations) +
                " with --preview; more bring DB a little nearer at a higher cost per pose)",
            0, 16);
  flags.Bool("collision-guard", &config.collision_guard,
             "keep the commanded posture out of self-contact (brake the chains that would touch)");
  flags.Double("collision-margin", &config.collision_margin, "m of clearance the collision guard keeps", 0.0, 0.05);
  if (!ParseNodeFlags(flags, argc, argv, name)) return 0;
  config.limiter.wrists = wrists == "pose" ? NonMocapRule::kFromPose : NonMocapRule::kZero;
  config.limiter.eyes = eyes == "pose" ? NonMocapRule::kFromPose : NonMocapRule::kZero;
  config.limiter.nominal_period = std::min(config.limiter.nominal_period, config.limiter.timeout);

  std::optional<KinematicModel> db;  // outlives the node, which refers to it
  return RunNode(name, [&] {
    db.emplace(KinematicModel::Db());
    return std::make_unique<LimiterNode>(*db, config);
  });
}
