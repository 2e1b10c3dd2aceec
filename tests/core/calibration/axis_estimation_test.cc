// The analytic Jacobians of the axis estimation's chain problems (axis_estimation.cc) against
// central differences, block by block, as the solver sees them (detail::ChainProblemBlocks): each
// marker's residual in the frame's angles, in the frame's correction of its parent's rotation and in
// the axis parameters (through the kinematics and through the markers' zero positions, which the
// reference pose makes depend on the axes); the parent markers' residuals; the per-frame refit's
// functor; the axis prior. Every chain, with and without the parent correction, and the symmetric
// pairs, whose right side maps onto the left's parameters through the mirror (B's x-z plane for
// the arms, the pelvis's mid-plane for the legs). Frames at the gimbal lock of their first joint
// group (the middle angle at 90 deg: shoulder or hip abduction, waist or neck roll) and away from
// it, and a performer facing the other way (the parent's rotation near pi).
#include "core/calibration/axis_estimation.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kStep = 1e-6;            // central-difference step (rad, m)
constexpr double kJacobianRelTol = 1e-6;  // analytic vs numeric, relative to max(1, the numeric column's norm)
constexpr double kMm = 1e-3;
constexpr double kDeg = M_PI / 180.0;
constexpr int kFramesPerSide = 8;         // frames of the ROM trial taken into each problem
constexpr double kRateHz = 30.0;          // the session's frame rate (frames are taken far apart)

// A calibration session as Calibrate starts the axis estimation: the zero configuration of a
// T-pose stand and DB's axes scaled to the performer, and the ROM trial.
struct Session {
  SyntheticSession s;
  LabelledMarkers markers;
  ZeroConfiguration zero;
  KinematicModel start = KinematicModel::Db();
  Eigen::VectorXd theta_ref;
};

const Session& TheSession() {
  static const Session session = [] {
    Session out;
    const KinematicModel db = KinematicModel::Db();
    SyntheticSessionOptions so;
    so.seed = 3;
    so.reference_pose = "tpose";
    so.rate_hz = kRateHz;
    so.free_seconds = 0.0;
    out.s = MakeSyntheticSession(db, so);
    out.markers = LabelsFromModel(out.s.truth, out.s.rom.markers, "LSHO", "RSHO");
    // marker weights away from 1: the residuals are sqrt(w) (h - y)
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> w(0.5, 2.0);
    for (int i = 0; i < out.markers.size(); ++i) out.markers.weights.push_back(w(rng));
    FrameWindow window;
    window.first = 0;
    window.last = out.s.zero.markers.num_frames() - 1;
    out.zero = MeasureZeroConfiguration(out.s.zero.markers, out.markers, window);
    ScaleDbAxesToPerformer(out.start, out.zero, out.markers);
    // a reference pose with every chain but the waist away from 0 (the waist must be 0), so that
    // every chain's markers' zero positions depend on its axes
    out.theta_ref = ReferencePose(db, "tpose");
    for (const auto& [joint, deg] : {std::pair{"neck_pitch", 15.0}, {"neck_yaw", -10.0}, {"l_elbow", 20.0},
                                     {"r_elbow", 25.0}, {"l_hip_flex", 20.0}, {"r_hip_flex", 15.0},
                                     {"l_knee", 30.0}, {"r_knee", 25.0}, {"l_ankle", -10.0}, {"r_ankle", 5.0}}) {
      out.theta_ref[db.JointIndex(joint)] = deg * kDeg;
    }
    return out;
  }();
  return session;
}

// The ROM trial turned by pi about the world's vertical: the performer faces the other way, and
// the parents' rotation vectors lie near pi.
MarkerTrial FacingTheOtherWay(const MarkerTrial& rom) {
  MarkerTrial out = rom;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (Eigen::Matrix3Xd& frame : out.frames) {
    for (int c = 0; c < frame.cols(); ++c) {
      if (frame.col(c).allFinite()) frame.col(c) = R * frame.col(c);
    }
  }
  return out;
}

struct Case {
  const char* name;
  Chain chain;
  bool symmetric;
  bool parent_correction;  // the chain's parent's rotation estimated with it
  bool other_way = false;  // FacingTheOtherWay
};

std::string CaseName(const ::testing::TestParamInfo<Case>& info) { return info.param.name; }

// The largest error of a group of columns (relative to max(1, |numeric column|)) and where.
struct GroupError {
  double error = 0.0;
  std::string where;
  int columns = 0;
  void Add(double e, const std::string& at) {
    ++columns;
    if (e >= error) error = e, where = at;
  }
};

// Compares every column of every parameter block of `cost` at `x` with central differences.
// `group(b, c)` names the group column c of block b belongs to ("angles", "correction", "axes");
// each column's error is added to errors[group].
void CompareWithCentralDifferences(const ceres::CostFunction& cost, std::vector<std::vector<double>> x,
                                   const std::function<std::string(int, int)>& group, const std::string& where,
                                   std::map<std::string, GroupError>& errors) {
  const int R = cost.num_residuals();
  const int B = static_cast<int>(x.size());
  ASSERT_EQ(B, static_cast<int>(cost.parameter_block_sizes().size()));
  std::vector<const double*> params(B);
  for (int b = 0; b < B; ++b) params[b] = x[b].data();
  std::vector<double> r(R);
  std::vector<std::vector<double>> J(B);
  std::vector<double*> jacobians(B);
  for (int b = 0; b < B; ++b) {
    J[b].assign(static_cast<size_t>(R) * x[b].size(), std::nan(""));
    jacobians[b] = J[b].data();
  }
  ASSERT_TRUE(cost.Evaluate(params.data(), r.data(), jacobians.data())) << where;
  std::vector<double> rp(R), rm(R);
  for (int b = 0; b < B; ++b) {
    const int n = static_cast<int>(x[b].size());
    for (int c = 0; c < n; ++c) {
      const double x0 = x[b][c];
      x[b][c] = x0 + kStep;
      ASSERT_TRUE(cost.Evaluate(params.data(), rp.data(), nullptr));
      x[b][c] = x0 - kStep;
      ASSERT_TRUE(cost.Evaluate(params.data(), rm.data(), nullptr));
      x[b][c] = x0;
      double diff2 = 0.0, num2 = 0.0;
      for (int i = 0; i < R; ++i) {
        const double numeric = (rp[i] - rm[i]) / (2.0 * kStep);
        const double analytic = J[b][static_cast<size_t>(i) * n + c];
        diff2 += (analytic - numeric) * (analytic - numeric);
        num2 += numeric * numeric;
      }
      const double error = std::sqrt(diff2) / std::max(1.0, std::sqrt(num2));
      const std::string at = where + ", block " + std::to_string(b) + " column " + std::to_string(c);
      EXPECT_LT(error, kJacobianRelTol) << group(b, c) << ": " << at << " (numeric column norm " << std::sqrt(num2)
                                        << ")";
      errors[group(b, c)].Add(error, at);
    }
  }
}

class ChainJacobians : public ::testing::TestWithParam<Case> {};

TEST_P(ChainJacobians, MatchCentralDifferences) {
  const Case& c = GetParam();
  const Session& session = TheSession();
  AxisEstimationOptions options;
  options.symmetric = c.symmetric;
  options.parent_correction.clear();
  if (c.parent_correction) options.parent_correction = {std::string(ChainName(c.chain))};
  const MarkerTrial rom = c.other_way ? FacingTheOtherWay(session.s.rom.markers) : session.s.rom.markers;
  const int last = rom.num_frames() - 1;
  options.frame_step = rom.num_frames() / kFramesPerSide;
  detail::ChainProblemBlocks problem(session.start, session.zero, session.markers, session.theta_ref, rom, 0, last,
                                     c.chain, options);
  ASSERT_EQ(problem.parent_correction(), c.parent_correction);
  ASSERT_GE(problem.num_frames(), (c.symmetric ? 2 : 1) * kFramesPerSide / 2);  // some are occluded
  const int n = problem.axis_size() / 2;
  ASSERT_EQ(problem.frame_size(), n + (c.parent_correction ? 3 : 0));
  if (c.symmetric) {
    // both sides' frames are in the problem: the right side's through the mirror
    bool right = false;
    for (int f = 0; f < problem.num_frames(); ++f) right |= problem.frame_chain(f) != c.chain;
    ASSERT_TRUE(right);
  }

  // the axis parameters a few millimetres off their start
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> axis = problem.axis_parameters();
  for (double& a : axis) a += 5.0 * kMm * u(rng);
  // the correction: exactly 0 (where the solve starts), tiny (the left Jacobian's series), and
  // larger than any parent's noise makes it
  const Eigen::Vector3d corrections[] = {Eigen::Vector3d::Zero(), Eigen::Vector3d(1e-7, -2e-7, 5e-8),
                                         Eigen::Vector3d(0.05, -0.08, 0.1), Eigen::Vector3d(0.4, -0.3, 0.2)};

  std::map<std::string, GroupError> errors;
  int near_lock = 0;
  for (int f = 0; f < problem.num_frames(); ++f) {
    const std::vector<std::string> joints = problem.frame_joints(f);
    ASSERT_EQ(static_cast<int>(joints.size()), n);
    // the middle joint of the chain's first group: at the gimbal lock in every other frame
    int middle = -1;
    for (int k = 0; k < n; ++k) {
      if (joints[k].find("abd") != std::string::npos || joints[k].find("roll") != std::string::npos) {
        middle = k;
        break;
      }
    }
    ASSERT_GE(middle, 0) << "no abduction or roll joint in " << ChainName(problem.frame_chain(f));
    for (const bool lock : {false, true}) {
      std::vector<double> frame(problem.frame_size());
      for (int k = 0; k < n; ++k) frame[k] = 0.6 * u(rng);
      frame[middle] = lock ? 0.5 * M_PI : 0.4 * u(rng);
      if (c.parent_correction) {
        const Eigen::Vector3d& w = corrections[(2 * f + lock) % 4];
        for (int k = 0; k < 3; ++k) frame[n + k] = w[k];
      }
      near_lock += lock;
      const std::string where = std::string(ChainName(problem.frame_chain(f))) + " frame " + std::to_string(f) +
                                (lock ? " at the gimbal lock" : "");
      auto group = [&](int block, int column) -> std::string {
        if (block == 1) return "axes";
        return column < n ? "angles" : "correction";
      };
      for (int m = 0; m < problem.num_markers(f); ++m) {
        const std::unique_ptr<ceres::CostFunction> block = problem.MarkerBlock(f, m);
        CompareWithCentralDifferences(*block, {frame, axis}, group, where + " marker " + std::to_string(m), errors);
      }
      if (c.parent_correction) {
        const std::unique_ptr<ceres::CostFunction> block = problem.ParentBlock(f);
        ASSERT_NE(block, nullptr);
        EXPECT_EQ(block->num_residuals(), 3 * problem.num_parent_markers(f));
        CompareWithCentralDifferences(*block, {frame}, [&](int, int column) {
          return std::string(column < n ? "parent markers' angles" : "parent markers' correction");
        }, where + " parent markers", errors);
      } else {
        EXPECT_EQ(problem.ParentBlock(f), nullptr);
      }
      // the per-frame refit in its variables phi, with this frame's correction and the axes held
      problem.SetParameters(f, frame, axis);
      std::vector<double> phi(n);
      for (int k = 0; k < n; ++k) phi[k] = 1.2 * u(rng);
      const std::unique_ptr<ceres::CostFunction> refit = problem.FrameAnglesBlock(f);
      CompareWithCentralDifferences(*refit, {phi}, [](int, int) { return std::string("refit phi"); },
                                    where + " refit", errors);
    }
  }
  EXPECT_GT(near_lock, 0);
  for (const char* g : {"angles", "axes", "refit phi"}) EXPECT_GT(errors[g].columns, 0) << g;
  if (c.parent_correction) {
    for (const char* g : {"correction", "parent markers' angles", "parent markers' correction"}) {
      EXPECT_GT(errors[g].columns, 0) << g;
    }
  }
  std::string line = std::string(c.name) + ": " + std::to_string(problem.num_frames()) + " frames; largest error";
  for (const auto& [g, e] : errors) {
    char text[160];
    std::snprintf(text, sizeof(text), " %s %.1e (%d columns)", g.c_str(), e.error, e.columns);
    line += text;
  }
  std::printf("%s\n", line.c_str());
}

INSTANTIATE_TEST_SUITE_P(
    AxisEstimation, ChainJacobians,
    ::testing::Values(Case{"head", Chain::kHead, false, false}, Case{"head_corrected", Chain::kHead, false, true},
                      Case{"torso", Chain::kTorso, false, false}, Case{"torso_corrected", Chain::kTorso, false, true},
                      Case{"left_arm", Chain::kLeftArm, false, false},
                      Case{"left_arm_corrected", Chain::kLeftArm, false, true},
                      Case{"right_arm", Chain::kRightArm, false, false},
                      Case{"left_leg", Chain::kLeftLeg, false, false},
                      Case{"left_leg_corrected", Chain::kLeftLeg, false, true},
                      Case{"right_leg_corrected", Chain::kRightLeg, false, true},
                      Case{"arms_symmetric", Chain::kLeftArm, true, false},
                      Case{"arms_symmetric_corrected", Chain::kLeftArm, true, true},
                      Case{"legs_symmetric", Chain::kLeftLeg, true, false},
                      Case{"legs_symmetric_corrected", Chain::kLeftLeg, true, true},
                      Case{"arms_symmetric_corrected_other_way", Chain::kLeftArm, true, true, true},
                      Case{"legs_symmetric_corrected_other_way", Chain::kLeftLeg, true, true, true}),
    CaseName);

TEST(AxisEstimationJacobians, AxisPriorMatchesCentralDifferences) {
  const std::vector<double> a0 = {0.01, -0.2, 0.3, 0.05, -0.07, 0.12, 0.0, 0.4};
  const std::unique_ptr<ceres::CostFunction> prior = detail::ChainProblemBlocks::AxisPriorBlock(a0, 0.004);
  std::vector<double> a = a0;
  for (size_t i = 0; i < a.size(); ++i) a[i] += 0.001 * static_cast<double>(i) - 0.003;
  std::map<std::string, GroupError> errors;
  CompareWithCentralDifferences(*prior, {a}, [](int, int) { return std::string("prior"); }, "axis prior", errors);
  EXPECT_EQ(errors["prior"].columns, 8);
}

TEST(AxisEstimationJacobians, ASymmetricProblemIsNamedByItsLeftChain) {
  const Session& session = TheSession();
  AxisEstimationOptions options;
  options.symmetric = true;
  EXPECT_THROW(detail::ChainProblemBlocks(session.start, session.zero, session.markers, session.theta_ref,
                                          session.s.rom.markers, 0, 10, Chain::kRightArm, options),
               std::invalid_argument);
}

}  // namespace
}  // namespace mimic
