#include "sim/planning/transition_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <tuple>
#include <utility>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/stride/STRIDE.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

namespace mimic {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

// Joint angles this close outside a limit (rad) count as on it (clamped): CSV rounding.
constexpr double kLimitSlack = 1e-9;
// Simplification rounds (vertex reduction + shortcutting) at most, each until no change.
constexpr int kSimplifyRounds = 8;

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// OMPL's seeding is process-wide: seeded plans take this lock from reseeding to the end of the search.
std::mutex& SeedMutex() {
  static std::mutex mutex;
  return mutex;
}

// OMPL prints informational messages on every solve; keep warnings and errors only.
void QuietOmpl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
}

const double* Values(const ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }

std::string Format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, a);
  return buf;
}

// "r_hand with torso (12.3 mm deep), ..." for contacts closer than `margin`.
std::string DescribeContacts(const std::vector<ShapeContact>& contacts) {
  std::string s;
  std::vector<std::pair<std::string, std::string>> named;
  for (const ShapeContact& c : contacts) {
    // one entry per body pair: the deepest (contacts come deepest first)
    const std::pair<std::string, std::string> bodies{c.body1, c.body2};
    if (std::find(named.begin(), named.end(), bodies) != named.end()) continue;
    named.push_back(bodies);
    if (!s.empty()) s += ", ";
    s += c.body1 + " with " + c.body2 + " (" +
         (c.distance < 0.0 ? Format("%.1f mm deep", -1e3 * c.distance) : Format("%.1f mm apart", 1e3 * c.distance)) +
         ")";
  }
  return s;
}

}  // namespace

const char* PlannerAlgorithmName(PlannerAlgorithm algorithm) {
  switch (algorithm) {
    case PlannerAlgorithm::kRRTConnect: return "RRTConnect";
    case PlannerAlgorithm::kBiEST: return "BiEST";
    case PlannerAlgorithm::kBKPIECE1: return "BKPIECE1";
    case PlannerAlgorithm::kLBKPIECE1: return "LBKPIECE1";
    case PlannerAlgorithm::kSTRIDE: return "STRIDE";
  }
  return "?";
}

PlannerAlgorithm ParsePlannerAlgorithm(const std::string& name) {
  for (PlannerAlgorithm a : {PlannerAlgorithm::kRRTConnect, PlannerAlgorithm::kBiEST, PlannerAlgorithm::kBKPIECE1,
                             PlannerAlgorithm::kLBKPIECE1, PlannerAlgorithm::kSTRIDE})
    if (name == PlannerAlgorithmName(a)) return a;
  throw std::invalid_argument("unknown planner '" + name + "' (RRTConnect, BiEST, BKPIECE1, LBKPIECE1, STRIDE)");
}

const char* PlanStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kBadRequest: return "bad request";
    case PlanStatus::kStartInvalid: return "start invalid";
    case PlanStatus::kGoalInvalid: return "goal invalid";
    case PlanStatus::kNoPathInTime: return "no path in time";
  }
  return "?";
}

void PlannerOptions::Validate() const {
  auto fail = [](const std::string& field, const std::string& rule, double value) {
    throw std::invalid_argument("PlannerOptions." + field + " must be " + rule + " (got " + Format("%g", value) + ")");
  };
  if (!(margin >= 0.0) || !std::isfinite(margin)) fail("margin", ">= 0 m", margin);
  if (!(resolution > 0.0) || !std::isfinite(resolution)) fail("resolution", "> 0 rad", resolution);
  if (!(solve_time > 0.0) || !std::isfinite(solve_time)) fail("solve_time", "> 0 s", solve_time);
  if (!(simplify_time >= 0.0) || !std::isfinite(simplify_time)) fail("simplify_time", ">= 0 s", simplify_time);
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0)) fail("velocity_scale", "in (0, 1]", velocity_scale);
  if (!(acceleration_scale > 0.0 && acceleration_scale <= 1.0))
    fail("acceleration_scale", "in (0, 1]", acceleration_scale);
  if (!(range >= 0.0) || !std::isfinite(range)) fail("range", ">= 0 rad", range);
}

// ---------------------------------------------------------------------------------------------
// The planner's state: limits, the collision checker, OMPL's space, and the validity rules.

struct TransitionPlanner::Impl {
  Impl(const KinematicModel& db, PlannerOptions opts)
      : options(std::move(opts)),
        checker(db, options.model_path.empty() ? DbUrdfPath() : options.model_path),
        margin_in_use(options.margin) {
    const int n = db.num_joints();
    lower.resize(n);
    upper.resize(n);
    velocity.resize(n);
    acceleration.resize(n);
    for (int j = 0; j < n; ++j) {
      const Joint& joint = db.joint(j);
      joint_names.push_back(joint.name);
      if (!(joint.upper > joint.lower))
        throw std::invalid_argument("TransitionPlanner: joint " + joint.name + " has an empty position range");
      if (!(joint.velocity > 0.0))
        throw std::invalid_argument("TransitionPlanner: joint " + joint.name + " has no velocity limit");
      if (!(joint.acceleration > 0.0))
        throw std::invalid_argument("TransitionPlanner: joint " + joint.name + " has no acceleration limit");
      lower[j] = joint.lower;
      upper[j] = joint.upper;
      velocity[j] = joint.velocity * options.velocity_scale;
      acceleration[j] = joint.acceleration * options.acceleration_scale;
    }
    scratch.resize(n);
  }

  // Within the position limits (exactly: OMPL's states never leave the box).
  bool WithinLimits(const double* q) const {
    for (int j = 0; j < lower.size(); ++j)
      if (!(q[j] >= lower[j] && q[j] <= upper[j])) return false;
    return true;
  }

  // A valid state: within limits and clear by the request's margin.
  bool StateValid(const double* q) { return WithinLimits(q) && checker.IsFree(q, margin_in_use); }

  // Number of steps of the motion a -> b: no joint moves more than the resolution per step.
  int Steps(const double* a, const double* b) const {
    double largest = 0.0;
    for (int j = 0; j < lower.size(); ++j) largest = std::max(largest, std::abs(b[j] - a[j]));
    return std::max(1, static_cast<int>(std::ceil(largest / options.resolution)));
  }

  // The state at fraction k / n of a -> b, in `scratch`.
  const double* Between(const double* a, const double* b, int k, int n) {
    const double t = static_cast<double>(k) / n;
    for (int j = 0; j < lower.size(); ++j) scratch[j] = a[j] + t * (b[j] - a[j]);
    return scratch.data();
  }

  // The motion a -> b, with b and every intermediate step checked (a is assumed valid), coarse to
  // fine so that a collision is usually found after few checks: each intermediate index once.
  bool MotionValid(const double* a, const double* b) {
    if (!StateValid(b)) return false;
    const int n = Steps(a, b);
    int stride = 1;
    while (stride * 2 < n) stride *= 2;
    for (; stride >= 1; stride /= 2)
      for (int k = stride; k < n; k += 2 * stride)
        if (!StateValid(Between(a, b, k, n))) return false;
    return true;
  }

  // As MotionValid, from a towards b in order; on failure `last_valid` is the fraction of the
  // motion to the last valid step.
  bool MotionValidInOrder(const double* a, const double* b, double& last_valid) {
    const int n = Steps(a, b);
    for (int k = 1; k <= n; ++k) {
      if (!StateValid(k == n ? b : Between(a, b, k, n))) {
        last_valid = static_cast<double>(k - 1) / n;
        return false;
      }
    }
    return true;
  }

  // Why a posture is invalid ("" when it is valid): limits, penetration, then the margin.
  std::string Explain(const Eigen::VectorXd& q, double margin, std::vector<ShapeContact>* contacts_out) {
    std::string limits;
    for (int j = 0; j < lower.size(); ++j) {
      if (q[j] < lower[j] - kLimitSlack || q[j] > upper[j] + kLimitSlack) {
        if (!limits.empty()) limits += ", ";
        const bool below = q[j] < lower[j];
        limits += joint_names[j] + " = " + Format("%.4f rad", q[j]) + (below ? " below its lower limit " : " above its upper limit ") +
                  Format("%.4f rad", below ? lower[j] : upper[j]);
      }
    }
    if (!limits.empty()) return "outside DB's limits: " + limits;
    std::vector<ShapeContact> contacts = checker.Contacts(q, 0.0);
    if (!contacts.empty()) {
      const std::string text = "in collision: " + DescribeContacts(contacts);
      if (contacts_out) *contacts_out = std::move(contacts);
      return text;
    }
    if (margin > 0.0) {
      contacts = checker.Contacts(q, margin);
      if (!contacts.empty()) {
        const std::string text =
            "closer than the margin " + Format("%.1f mm", 1e3 * margin) + ": " + DescribeContacts(contacts);
        if (contacts_out) *contacts_out = std::move(contacts);
        return text;
      }
    }
    return "";
  }

  // Builds OMPL's space over DB's position limits, with this object's validity rules.
  void SetUpOmpl();

  PlannerOptions options;
  CollisionChecker checker;
  std::vector<std::string> joint_names;
  Eigen::VectorXd lower, upper;               // DB's position limits (rad)
  Eigen::VectorXd velocity, acceleration;     // scaled limits of the timing (rad/s, rad/s^2)
  Eigen::VectorXd scratch;                    // (num_joints x 1) one intermediate state
  double margin_in_use;                       // the current request's margin (m)
  ob::SpaceInformationPtr si;
};

namespace {

// OMPL's state validity: Impl::StateValid.
class DbStateValidityChecker : public ob::StateValidityChecker {
 public:
  DbStateValidityChecker(const ob::SpaceInformationPtr& si, TransitionPlanner::Impl* impl)
      : ob::StateValidityChecker(si), impl_(impl) {}
  bool isValid(const ob::State* state) const override { return impl_->StateValid(Values(state)); }

 private:
  TransitionPlanner::Impl* impl_;
};

// OMPL's motion validity: every joint stepped by at most the resolution (OMPL's discrete
// validator steps by the Euclidean distance, which in 30 dimensions checks far more states).
class JointStepMotionValidator : public ob::MotionValidator {
 public:
  JointStepMotionValidator(const ob::SpaceInformationPtr& si, TransitionPlanner::Impl* impl)
      : ob::MotionValidator(si), impl_(impl) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = impl_->MotionValid(Values(s1), Values(s2));
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    double fraction = 0.0;
    const bool ok = impl_->MotionValidInOrder(Values(s1), Values(s2), fraction);
    if (ok) {
      ++valid_;
      return true;
    }
    if (last_valid.first) si_->getStateSpace()->interpolate(s1, s2, fraction, last_valid.first);
    last_valid.second = fraction;
    ++invalid_;
    return false;
  }

 private:
  TransitionPlanner::Impl* impl_;
};

ob::PlannerPtr MakePlanner(PlannerAlgorithm algorithm, const ob::SpaceInformationPtr& si, double range) {
  switch (algorithm) {
    case PlannerAlgorithm::kRRTConnect: {
      auto p = std::make_shared<og::RRTConnect>(si);
      if (range > 0.0) p->setRange(range);
      return p;
    }
    case PlannerAlgorithm::kBiEST: {
      auto p = std::make_shared<og::BiEST>(si);
      if (range > 0.0) p->setRange(range);
      return p;
    }
    case PlannerAlgorithm::kBKPIECE1: {
      auto p = std::make_shared<og::BKPIECE1>(si);
      if (range > 0.0) p->setRange(range);
      return p;
    }
    case PlannerAlgorithm::kLBKPIECE1: {
      auto p = std::make_shared<og::LBKPIECE1>(si);
      if (range > 0.0) p->setRange(range);
      return p;
    }
    case PlannerAlgorithm::kSTRIDE: {
      auto p = std::make_shared<og::STRIDE>(si);
      if (range > 0.0) p->setRange(range);
      return p;
    }
  }
  throw std::invalid_argument("unknown planner algorithm");
}

}  // namespace

void TransitionPlanner::Impl::SetUpOmpl() {
  const int n = static_cast<int>(lower.size());
  auto space = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int j = 0; j < n; ++j) {
    bounds.setLow(j, lower[j]);
    bounds.setHigh(j, upper[j]);
    space->setDimensionName(j, joint_names[j]);
  }
  space->setBounds(bounds);
  si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(std::make_shared<DbStateValidityChecker>(si, this));
  si->setMotionValidator(std::make_shared<JointStepMotionValidator>(si, this));
  si->setup();
}

// ---------------------------------------------------------------------------------------------

TransitionPlanner::TransitionPlanner(const KinematicModel& db, PlannerOptions options) {
  options.Validate();
  QuietOmpl();
  impl_ = std::make_unique<Impl>(db, std::move(options));
  impl_->SetUpOmpl();
}

TransitionPlanner::~TransitionPlanner() = default;

int TransitionPlanner::num_joints() const { return static_cast<int>(impl_->lower.size()); }
const PlannerOptions& TransitionPlanner::options() const { return impl_->options; }
const Eigen::VectorXd& TransitionPlanner::lower_limit() const { return impl_->lower; }
const Eigen::VectorXd& TransitionPlanner::upper_limit() const { return impl_->upper; }
const Eigen::VectorXd& TransitionPlanner::velocity_limit() const { return impl_->velocity; }
const Eigen::VectorXd& TransitionPlanner::acceleration_limit() const { return impl_->acceleration; }
CollisionChecker& TransitionPlanner::checker() { return impl_->checker; }

std::string TransitionPlanner::Explain(const Eigen::VectorXd& q, double margin) {
  if (q.size() != num_joints())
    return "has " + std::to_string(q.size()) + " joint angles, expected " + std::to_string(num_joints());
  if (!q.allFinite()) return "has a joint angle that is not finite";
  return impl_->Explain(q, margin, nullptr);
}

bool TransitionPlanner::IsValid(const Eigen::VectorXd& q) {
  if (q.size() != num_joints() || !q.allFinite()) return false;
  impl_->margin_in_use = impl_->options.margin;
  return impl_->StateValid(q.data());
}

bool TransitionPlanner::IsMotionValid(const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to) {
  if (q_from.size() != num_joints() || q_to.size() != num_joints() || !q_from.allFinite() || !q_to.allFinite())
    return false;
  impl_->margin_in_use = impl_->options.margin;
  return impl_->StateValid(q_from.data()) && impl_->MotionValid(q_from.data(), q_to.data());
}

PlanResult TransitionPlanner::Plan(const Eigen::VectorXd& q_start_in, const Eigen::VectorXd& q_goal_in) {
  Impl& im = *impl_;
  const Clock::time_point t_begin = Clock::now();
  PlanResult result;
  auto finish = [&](PlanStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.total_seconds = Seconds(t_begin, Clock::now());
    return std::move(result);
  };

  // the request: sizes, finite values, limits (clamping CSV rounding), collisions
  const int n = num_joints();
  if (q_start_in.size() != n || q_goal_in.size() != n)
    return finish(PlanStatus::kBadRequest, "start has " + std::to_string(q_start_in.size()) + " and goal " +
                                               std::to_string(q_goal_in.size()) + " joint angles, expected " +
                                               std::to_string(n));
  if (!q_start_in.allFinite()) return finish(PlanStatus::kBadRequest, "start posture has a non-finite joint angle");
  if (!q_goal_in.allFinite()) return finish(PlanStatus::kBadRequest, "goal posture has a non-finite joint angle");
  for (const auto& [q, status, what] : {std::tuple{&q_start_in, PlanStatus::kStartInvalid, "start"},
                                        std::tuple{&q_goal_in, PlanStatus::kGoalInvalid, "goal"}}) {
    const std::string why = im.Explain(*q, 0.0, &result.contacts);
    if (!why.empty()) return finish(status, std::string(what) + " posture " + why);
  }
  const Eigen::VectorXd q_start = q_start_in.cwiseMax(im.lower).cwiseMin(im.upper);
  const Eigen::VectorXd q_goal = q_goal_in.cwiseMax(im.lower).cwiseMin(im.upper);

  // the margin: the option's, or half an end's clearance when an end is closer than that
  double margin = im.options.margin;
  if (margin > 0.0) {
    const double clearance =
        std::min(im.checker.Clearance(q_start, im.options.margin), im.checker.Clearance(q_goal, im.options.margin));
    if (clearance < im.options.margin) margin = 0.5 * std::max(0.0, clearance);
  }
  im.margin_in_use = margin;
  result.margin = margin;

  // the straight line, when free
  if (im.MotionValid(q_start.data(), q_goal.data())) {
    result.direct = true;
    result.path = {q_start, q_goal};
  } else {
    // search: OMPL over DB's joint box; seeded requests reseed OMPL and hold the seed lock
    std::unique_lock<std::mutex> seed_lock;
    if (im.options.seed != 0) {
      seed_lock = std::unique_lock<std::mutex>(SeedMutex());
      const ompl::msg::LogLevel level = ompl::msg::getLogLevel();
      ompl::msg::setLogLevel(ompl::msg::LOG_NONE);  // OMPL complains that seeding restarts its sequence
      ompl::RNG::setSeed(im.options.seed);
      ompl::msg::setLogLevel(level);
    }
    ob::ScopedState<ob::RealVectorStateSpace> start(im.si), goal(im.si);
    for (int j = 0; j < n; ++j) {
      start[j] = q_start[j];
      goal[j] = q_goal[j];
    }
    auto pdef = std::make_shared<ob::ProblemDefinition>(im.si);
    pdef->setStartAndGoalStates(start, goal);
    ob::PlannerPtr planner = MakePlanner(im.options.algorithm, im.si, im.options.range);
    planner->setProblemDefinition(pdef);
    planner->setup();
    const Clock::time_point t_solve = Clock::now();
    const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(im.options.solve_time));
    result.solve_seconds = Seconds(t_solve, Clock::now());
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      ob::PlannerData data(im.si);
      planner->getPlannerData(data);
      return finish(PlanStatus::kNoPathInTime,
                    std::string("no collision-free path found within ") + Format("%g s", im.options.solve_time) +
                        " (" + PlannerAlgorithmName(im.options.algorithm) + ", " +
                        std::to_string(data.numVertices()) + " states explored, OMPL status: " + status.asString() +
                        ")");
    }
    og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
    result.raw_waypoints = static_cast<int>(path.getStateCount());

    // shorten: vertex reduction and shortcutting until nothing changes or the budget is spent
    const Clock::time_point t_simplify = Clock::now();
    if (im.options.simplify_time > 0.0) {
      og::PathSimplifier simplifier(im.si);
      const ob::PlannerTerminationCondition ptc = ob::timedPlannerTerminationCondition(im.options.simplify_time);
      for (int round = 0; round < kSimplifyRounds && !ptc; ++round) {
        bool changed = simplifier.reduceVertices(path);
        if (!ptc) changed = simplifier.shortcutPath(path) || changed;
        if (!changed) break;
      }
      if (!ptc) simplifier.collapseCloseVertices(path);
    }
    result.simplify_seconds = Seconds(t_simplify, Clock::now());
    for (size_t i = 0; i < path.getStateCount(); ++i) {
      const double* v = Values(path.getState(i));
      result.path.emplace_back(Eigen::Map<const Eigen::VectorXd>(v, n));
    }
    result.path.front() = q_start;
    result.path.back() = q_goal;
  }

  // timing
  result.trajectory = JointTrajectory::Timed(result.path, im.velocity, im.acceleration);
  return finish(PlanStatus::kSolved, "");
}

}  // namespace mimic
