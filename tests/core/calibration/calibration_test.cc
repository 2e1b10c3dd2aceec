// Calibration (paper Sections 3-5) on synthetic performers whose truth is known: random,
// asymmetric performers (segments +-10 % per side, axes up to 15 mm off their link origins,
// markers 3-6 cm off the bone), a full-range ROM through the shoulder singularity, sway in the
// zero trial. The full sweep (more seeds, 1 mm noise, full frame rate) is
// tests/bench/calibration_benchmark (BM_SeedSweep).
#include "core/calibration/calibrate.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "core/calibration/plausibility.h"
#include "core/convert/convert.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = M_PI / 180.0;
// Targets at 0.2 mm noise (issue 13): every axis within 1 mm, joint RMS on the free motion <= 0.3 deg.
constexpr double kAxisTarget = 1.0 * kMm;
constexpr double kJointRmsTarget = 0.3 * kDeg;
// Seeds in ctest; frames at 60 Hz keep the suite short (the benchmark sweeps at 120 Hz).
constexpr int kSeeds = 20;
constexpr double kTestRate = 60.0;
// At 1 mm noise (no target in the issue): the benchmark's sweep over 40 seeds at 120 Hz
// (BM_SeedSweep/1000/40) gives a worst axis of 1.43 mm (seed 2, waist_roll) and a worst joint RMS
// of 0.34 deg (seed 2); at the test's 60 Hz a fit has half the frames, so sqrt 2 times the spread:
// the axis limit is 2.0 mm (1.43 sqrt 2). Held exact, the parents' Arun poses gave 3.55 mm on
// seed 31 (ParentMarkerNoiseDoesNotPullTheAxes), which this test runs too. The joint RMS is mostly
// the per-frame IK's own noise, which the frame rate does not change: 0.5 deg, 1.5 times the worst.
constexpr double kOneMmAxisLimit = 2.0 * kMm;
constexpr double kOneMmJointRmsLimit = 0.5 * kDeg;
// The noise on the parent's markers alone (ParentMarkerNoiseDoesNotPullTheAxes).
constexpr double kParentNoise = 1.0 * kMm;
// The automatic window is a part of the stand whose mean sway tilts B a little.
constexpr double kAutomaticWindowAxisLimit = 1.5 * kMm;
// --symmetric against not, on a symmetric performer: the same or better, up to estimation noise.
constexpr double kSymmetricTolerance = 0.1 * kMm;
constexpr double kSymmetricJointTolerance = 0.02 * kDeg;
// --symmetric on an asymmetric performer: each axis no farther than this beyond the other side.
constexpr double kSymmetricBetweenTolerance = 1.0 * kMm;
// A pelvis off-centre against the shoulder markers (B's origin): 2 cm, as a performer standing with
// the trunk shifted sideways, or with the acromion markers placed off-centre, may have it.
constexpr double kPelvisShift = 0.02;
// A pelvis tilted sideways (HDM05's performer stands with 5.7 deg) or turned against the shoulders.
constexpr double kPelvisTilt = 6.0 * kDeg;
constexpr double kPelvisTurn = 6.0 * kDeg;

struct Accuracy {
  double axis = 0.0;  // worst axis-location error over the mocap joints (m)
  std::string worst_joint;
  double joint_rms = 0.0;  // RMS joint-angle error on the free motion over the mocap joints (rad)
  double worst_chain_rms = 0.0;
  bool all_converged = true;
};

Accuracy Measure(const PerformerModel& est, const SyntheticSession& s) {
  Accuracy a;
  const KinematicModel& truth = s.truth.kinematics;
  for (int j = 0; j < truth.num_joints(); ++j) {
    if (!truth.joint(j).mocap) continue;
    const double d = (est.kinematics.joint(j).q_B - truth.joint(j).q_B).norm();
    if (d > a.axis) {
      a.axis = d;
      a.worst_joint = truth.joint(j).name;
    }
  }
  for (const auto& [name, c] : est.chains) {
    a.worst_chain_rms = std::max(a.worst_chain_rms, c.rms_residual);
    a.all_converged &= c.convergence != ChainConvergence::kNotConverged;
  }
  if (s.free.markers.num_frames() > 0) {
    const ConvertedTrial c = ConvertTrial(est, s.free.markers, ModelColumns(est, s.free.markers), IkOptions{});
    double sum = 0.0;
    int n = 0;
    for (size_t f = 0; f < c.frames.size(); ++f) {
      for (int j = 0; j < truth.num_joints(); ++j) {
        if (!truth.joint(j).mocap) continue;
        const double e = c.frames[f].theta[j] - s.free.theta[f][j];
        sum += e * e;
        ++n;
      }
    }
    a.joint_rms = n ? std::sqrt(sum / n) : 0.0;
  }
  return a;
}

CalibrationOptions Options(const SyntheticSessionOptions& so, const SyntheticSession& s) {
  CalibrationOptions o;
  o.reference_pose = so.reference_pose;
  o.markerset = "synthetic";
  // the whole stand: its sway is periodic over it, so its mean posture is upright
  o.zero_first = 0;
  o.zero_last = s.zero.markers.num_frames() - 1;
  return o;
}

SyntheticSessionOptions Session(uint64_t seed, double noise) {
  SyntheticSessionOptions so;
  so.seed = seed;
  so.noise_sigma = noise;
  so.rate_hz = kTestRate;
  return so;
}

PerformerModel CalibrateSession(const SyntheticSession& s, const CalibrationOptions& o) {
  const LabelledMarkers lm = LabelsFromModel(s.truth, s.rom.markers, "LSHO", "RSHO");
  return Calibrate(KinematicModel::Db(), s.zero.markers, lm, s.rom.markers, lm, o);
}

TEST(Calibration, TwentyRandomPerformersFullRangeQuarterMillimetreNoise) {
  double worst_axis = 0.0, worst_joint = 0.0;
  int worst_axis_seed = 0, worst_joint_seed = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const SyntheticSessionOptions so = Session(seed, 0.2 * kMm);
    const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
    const PerformerModel est = CalibrateSession(s, Options(so, s));
    const Accuracy a = Measure(est, s);
    std::printf("seed %2d: worst axis %.3f mm (%s), joint RMS %.3f deg, worst chain RMS %.3f mm\n", seed, a.axis / kMm,
                a.worst_joint.c_str(), a.joint_rms / kDeg, a.worst_chain_rms / kMm);
    EXPECT_LT(a.axis, kAxisTarget) << "seed " << seed << " joint " << a.worst_joint;
    EXPECT_LE(a.joint_rms, kJointRmsTarget) << "seed " << seed;
    EXPECT_TRUE(a.all_converged) << "seed " << seed;
    for (const auto& [name, c] : est.chains) {
      EXPECT_NE(c.convergence, ChainConvergence::kNotConverged) << "seed " << seed << " chain " << name;
      EXPECT_LT(c.rms_residual, 1.0 * kMm) << "seed " << seed << " chain " << name;
    }
    // the waist's and neck's axes (up to 15 mm off their link origins) pass the midline check;
    // the other checks find these performers' sides, +-10 % each, apart by design
    for (const std::string& p : AssessModel(est, so.noise_sigma).problems) {
      EXPECT_EQ(p.find(" axis passes "), std::string::npos) << "seed " << seed << ": " << p;
    }
    if (a.axis > worst_axis) worst_axis = a.axis, worst_axis_seed = seed;
    if (a.joint_rms > worst_joint) worst_joint = a.joint_rms, worst_joint_seed = seed;
  }
  std::printf("worst axis %.3f mm (seed %d), worst joint RMS %.3f deg (seed %d)\n", worst_axis / kMm, worst_axis_seed,
              worst_joint / kDeg, worst_joint_seed);
  RecordProperty("worst_axis_mm", std::to_string(worst_axis / kMm));
  RecordProperty("worst_joint_rms_deg", std::to_string(worst_joint / kDeg));
}

// The CMU 41-marker set: 2 markers on the upper arms, thighs and shanks, whose poses the analytic
// initialisation takes from the segment beyond the elbow, knee or ankle.
TEST(Calibration, CmuMarkerSet) {
  for (int seed = 1; seed <= 5; ++seed) {
    SyntheticSessionOptions so = Session(100 + seed, 0.2 * kMm);
    so.variation.marker_set = "cmu";
    const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
    const Accuracy a = Measure(CalibrateSession(s, Options(so, s)), s);
    std::printf("cmu seed %d: worst axis %.3f mm (%s), joint RMS %.3f deg, worst chain RMS %.3f mm\n", 100 + seed,
                a.axis / kMm, a.worst_joint.c_str(), a.joint_rms / kDeg, a.worst_chain_rms / kMm);
    EXPECT_LT(a.axis, kAxisTarget) << "seed " << 100 + seed << " joint " << a.worst_joint;
    EXPECT_TRUE(a.all_converged) << "seed " << 100 + seed;
  }
}

TEST(Calibration, OneMillimetreNoise) {
  for (int seed : {1, 2, 3, 4, 5, 31}) {
    const SyntheticSessionOptions so = Session(seed, 1.0 * kMm);
    const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
    const PerformerModel est = CalibrateSession(s, Options(so, s));
    const Accuracy a = Measure(est, s);
    std::printf("seed %d at 1 mm: worst axis %.3f mm (%s), joint RMS %.3f deg\n", seed, a.axis / kMm,
                a.worst_joint.c_str(), a.joint_rms / kDeg);
    EXPECT_LT(a.axis, kOneMmAxisLimit) << "seed " << seed << " joint " << a.worst_joint;
    EXPECT_LE(a.joint_rms, kOneMmJointRmsLimit) << "seed " << seed;
    EXPECT_TRUE(a.all_converged) << "seed " << seed;
  }
}

// Errors in variables: each chain's parent (torso or pelvis) is posed by Arun's fit of its own
// markers, whose noise turns it about their centroid in every frame. Held exact, the chain's angles
// absorb that turn, a fixed axis cannot, and the axes are pulled toward the centroid: with 1 mm of
// noise on the torso's markers alone, the waist's roll axis of seed 31 (the worst of the benchmark's
// 40 seeds at 1 mm then, 3.55 mm) comes out 2.2 mm high on average over these draws, whatever the
// draw. With the parent's rotation estimated with the chain (AxisEstimationOptions::
// parent_correction), 0.67 mm. The mean error over the draws (the bias, the draws' own spread
// divided by sqrt 3) is bounded by the 1 mm axis target of the 0.2 mm case: a bias alone must not
// use it up.
TEST(Calibration, ParentMarkerNoiseDoesNotPullTheAxes) {
  const KinematicModel db = KinematicModel::Db();
  SyntheticSessionOptions so = Session(31, 0.0);
  so.free_seconds = 0.0;
  const SyntheticSession clean = MakeSyntheticSession(db, so);
  const KinematicModel& t = clean.truth.kinematics;
  constexpr int kDraws = 3;
  std::vector<SyntheticSession> noisy(kDraws, clean);
  for (int draw = 0; draw < kDraws; ++draw) {
    std::mt19937_64 rng(100 + draw);
    std::normal_distribution<double> noise(0.0, kParentNoise);
    MarkerTrial& rom = noisy[draw].rom.markers;
    for (Eigen::Matrix3Xd& frame : rom.frames) {
      for (int m = 0; m < rom.num_markers(); ++m) {
        const int i = clean.truth.MarkerIndex(rom.labels[m]);
        if (clean.truth.markers[i].part != BodyPart::kTorso || !frame.col(m).allFinite()) continue;
        for (int c = 0; c < 3; ++c) frame(c, m) += noise(rng);
      }
    }
  }
  // the largest mean axis error over the draws (m), its joint, and the waist roll axis's mean error
  auto bias = [&](bool parent_correction, std::string& worst_joint, Eigen::Vector3d& roll) {
    std::vector<Eigen::Vector3d> mean(t.num_joints(), Eigen::Vector3d::Zero());
    for (const SyntheticSession& s : noisy) {
      CalibrationOptions o = Options(so, s);
      if (!parent_correction) o.axes.parent_correction.clear();
      const PerformerModel est = CalibrateSession(s, o);
      for (int j = 0; j < t.num_joints(); ++j) {
        if (t.joint(j).mocap) mean[j] += (est.kinematics.joint(j).q_B - t.joint(j).q_B) / kDraws;
      }
    }
    double worst = 0.0;
    for (int j = 0; j < t.num_joints(); ++j) {
      if (mean[j].norm() > worst) worst = mean[j].norm(), worst_joint = t.joint(j).name;
    }
    roll = mean[t.JointIndex("waist_roll")];
    return worst;
  };
  std::string joint, held_joint;
  Eigen::Vector3d roll, held_roll;
  const double worst = bias(true, joint, roll), held = bias(false, held_joint, held_roll);
  std::printf("1 mm noise on the torso's markers, mean over %d draws: largest axis error %.3f mm (%s), waist_roll "
              "(%.2f, %.2f, %.2f) mm; with the parent's Arun pose held: %.3f mm (%s), waist_roll (%.2f, %.2f, %.2f) mm\n",
              kDraws, worst / kMm, joint.c_str(), roll.x() / kMm, roll.y() / kMm, roll.z() / kMm, held / kMm,
              held_joint.c_str(), held_roll.x() / kMm, held_roll.y() / kMm, held_roll.z() / kMm);
  EXPECT_LT(worst, kAxisTarget) << joint;
  // the case shows the defect: held, the parent's noise biases the axes beyond the target
  EXPECT_GT(held, kAxisTarget) << held_joint;
}

TEST(Calibration, TPoseReference) {
  SyntheticSessionOptions so = Session(7, 0.2 * kMm);
  so.reference_pose = "tpose";
  const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
  const Accuracy a = Measure(CalibrateSession(s, Options(so, s)), s);
  std::printf("T-pose: worst axis %.3f mm (%s), joint RMS %.3f deg\n", a.axis / kMm, a.worst_joint.c_str(), a.joint_rms / kDeg);
  EXPECT_LT(a.axis, kAxisTarget) << a.worst_joint;
  EXPECT_LE(a.joint_rms, kJointRmsTarget);
  EXPECT_TRUE(a.all_converged);
}

TEST(Calibration, AutomaticReferenceWindow) {
  // the stillest part of the stand, found by itself: its mean posture is upright only to within
  // the sway's mean over that part
  const SyntheticSessionOptions so = Session(2, 0.2 * kMm);
  const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
  CalibrationOptions o;
  o.markerset = "synthetic";
  const Accuracy a = Measure(CalibrateSession(s, o), s);
  std::printf("automatic window: worst axis %.3f mm (%s), joint RMS %.3f deg\n", a.axis / kMm, a.worst_joint.c_str(),
              a.joint_rms / kDeg);
  EXPECT_LT(a.axis, kAutomaticWindowAxisLimit) << a.worst_joint;
  EXPECT_LE(a.joint_rms, kJointRmsTarget);
}

// --symmetric on a performer whose sides mirror each other: never worse than without it, for the
// zero pose and the T-pose reference (at 90 deg abduction, the singularity).
TEST(Calibration, SymmetricNeverWorseOnASymmetricPerformer) {
  for (const char* pose : {"zero", "tpose"}) {
    for (int seed : {3, 11}) {
      SyntheticSessionOptions so = Session(seed, 0.2 * kMm);
      so.variation.symmetric = true;
      so.reference_pose = pose;
      const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
      CalibrationOptions o = Options(so, s);
      const Accuracy free = Measure(CalibrateSession(s, o), s);
      o.axes.symmetric = true;
      const PerformerModel est = CalibrateSession(s, o);
      const Accuracy sym = Measure(est, s);
      std::printf("%s seed %d: worst axis %.3f mm without --symmetric, %.3f mm with; joint RMS %.3f / %.3f deg\n", pose,
                  seed, free.axis / kMm, sym.axis / kMm, free.joint_rms / kDeg, sym.joint_rms / kDeg);
      EXPECT_LE(sym.axis, free.axis + kSymmetricTolerance) << pose << " seed " << seed;
      EXPECT_LE(sym.joint_rms, free.joint_rms + kSymmetricJointTolerance) << pose << " seed " << seed;
      EXPECT_TRUE(sym.all_converged) << pose << " seed " << seed;
    }
  }
}

// --symmetric on a performer whose sides mirror each other about the pelvis's mid-plane, which is
// not B's x-z plane (midway between the shoulder markers): the legs are mirrored about the
// pelvis's plane as its markers give it, so the hips land on the truth, not 2 cm to one side, and
// the model passes the plausibility checks (each hip's distance from the pelvis's midline).
TEST(Calibration, SymmetricLegsMirrorAboutThePelvisNotTheShoulders) {
  for (const char* pose : {"zero", "tpose"}) {
    SyntheticSessionOptions so = Session(3, 0.2 * kMm);
    so.variation.symmetric = true;
    so.variation.pelvis_shift = kPelvisShift;
    so.reference_pose = pose;
    const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
    const KinematicModel& t = s.truth.kinematics;
    ASSERT_NEAR(0.5 * (t.joint(t.JointIndex("l_hip_abd")).q_B.y() + t.joint(t.JointIndex("r_hip_abd")).q_B.y()),
                kPelvisShift, 1e-9);
    CalibrationOptions o = Options(so, s);
    const Accuracy free = Measure(CalibrateSession(s, o), s);
    o.axes.symmetric = true;
    const LabelledMarkers lm = LabelsFromModel(s.truth, s.rom.markers, "LSHO", "RSHO");
    CalibrationNotes notes;
    const PerformerModel est = Calibrate(KinematicModel::Db(), s.zero.markers, lm, s.rom.markers, lm, o, &notes);
    const Accuracy sym = Measure(est, s);
    const ModelAssessment judged = AssessModel(est, notes.noise);
    std::printf("%s, pelvis %.0f mm off B: worst axis %.3f mm (%s) without --symmetric, %.3f mm (%s) with; joint RMS "
                "%.3f / %.3f deg; hips at y %.1f / %.1f mm (truth %.1f / %.1f)\n", pose, kPelvisShift / kMm,
                free.axis / kMm, free.worst_joint.c_str(), sym.axis / kMm, sym.worst_joint.c_str(), free.joint_rms / kDeg,
                sym.joint_rms / kDeg, est.kinematics.joint(t.JointIndex("l_hip_abd")).q_B.y() / kMm,
                est.kinematics.joint(t.JointIndex("r_hip_abd")).q_B.y() / kMm,
                t.joint(t.JointIndex("l_hip_abd")).q_B.y() / kMm, t.joint(t.JointIndex("r_hip_abd")).q_B.y() / kMm);
    EXPECT_LT(sym.axis, kAxisTarget) << pose << ": " << sym.worst_joint;
    EXPECT_LE(sym.axis, free.axis + kSymmetricTolerance) << pose;
    EXPECT_LE(sym.joint_rms, free.joint_rms + kSymmetricJointTolerance) << pose;
    EXPECT_TRUE(sym.all_converged) << pose;
    std::string problems;
    for (const std::string& p : judged.problems) problems += p + "; ";
    EXPECT_TRUE(judged.plausible()) << pose << ": " << problems;
  }
}

// --symmetric on a performer whose sides mirror each other about a pelvis tilted sideways (one hip
// higher, as HDM05's performer stands: 5.7 deg) or turned against the trunk (B, from the shoulder
// markers): the hips are mirrored about the pelvis's own plane, from its markers, and each leg as
// the other relative to its hip, so the hips land on the truth, not at one height or one depth.
// The hips are ball joints (their two axes meet at the hip's centre, the point mirrored).
TEST(Calibration, SymmetricLegsMirrorAboutATiltedOrTurnedPelvis) {
  const KinematicModel db = KinematicModel::Db();
  const struct {
    const char* what;
    Eigen::Vector3d rotation;
  } pelvises[] = {{"tilted", Eigen::Vector3d(kPelvisTilt, 0.0, 0.0)},
                  {"turned", Eigen::Vector3d(0.0, 0.0, kPelvisTurn)},
                  {"tilted and turned", Eigen::Vector3d(-kPelvisTilt, 0.0, kPelvisTurn)}};
  for (const auto& pelvis : pelvises) {
    SyntheticSessionOptions so = Session(3, 0.2 * kMm);
    so.variation.symmetric = true;
    PerformerShape shape = RandomPerformerShape(db, so.seed, so.variation);
    for (const char* hip : {"l_hip_flex", "l_hip_abd", "r_hip_flex", "r_hip_abd"}) shape.axis_offset[hip].setZero();
    shape.pelvis_rotation = pelvis.rotation;
    so.shape = shape;
    const SyntheticSession s = MakeSyntheticSession(db, so);
    const KinematicModel& t = s.truth.kinematics;
    const Eigen::Vector3d hip_l = t.joint(t.JointIndex("l_hip_abd")).q_B, hip_r = t.joint(t.JointIndex("r_hip_abd")).q_B;
    const Eigen::Vector3d flex_l = t.joint(t.JointIndex("l_hip_flex")).q_B, flex_r = t.joint(t.JointIndex("r_hip_flex")).q_B;
    // the hips differ in height (tilt) or depth (turn) by far more than the target
    EXPECT_GT(std::max(std::abs(hip_l.z() - hip_r.z()), std::abs(flex_l.x() - flex_r.x())), 10.0 * kAxisTarget)
        << pelvis.what;
    CalibrationOptions o = Options(so, s);
    const Accuracy free = Measure(CalibrateSession(s, o), s);
    o.axes.symmetric = true;
    const LabelledMarkers lm = LabelsFromModel(s.truth, s.rom.markers, "LSHO", "RSHO");
    CalibrationNotes notes;
    const PerformerModel est = Calibrate(db, s.zero.markers, lm, s.rom.markers, lm, o, &notes);
    const Accuracy sym = Measure(est, s);
    const ModelAssessment judged = AssessModel(est, notes.noise);
    const Eigen::Vector3d est_l = est.kinematics.joint(t.JointIndex("l_hip_abd")).q_B;
    const Eigen::Vector3d est_r = est.kinematics.joint(t.JointIndex("r_hip_abd")).q_B;
    std::printf("pelvis %s: worst axis %.3f mm (%s) without --symmetric, %.3f mm (%s) with; joint RMS %.3f / %.3f deg; "
                "hip_abd y, z %.1f, %.1f / %.1f, %.1f mm (truth %.1f, %.1f / %.1f, %.1f); hip_flex x %.1f / %.1f mm "
                "(truth %.1f / %.1f)\n", pelvis.what, free.axis / kMm, free.worst_joint.c_str(), sym.axis / kMm,
                sym.worst_joint.c_str(), free.joint_rms / kDeg, sym.joint_rms / kDeg, est_l.y() / kMm, est_l.z() / kMm,
                est_r.y() / kMm, est_r.z() / kMm, hip_l.y() / kMm, hip_l.z() / kMm, hip_r.y() / kMm, hip_r.z() / kMm,
                est.kinematics.joint(t.JointIndex("l_hip_flex")).q_B.x() / kMm,
                est.kinematics.joint(t.JointIndex("r_hip_flex")).q_B.x() / kMm, flex_l.x() / kMm, flex_r.x() / kMm);
    EXPECT_LT(sym.axis, kAxisTarget) << pelvis.what << ": " << sym.worst_joint;
    EXPECT_LE(sym.axis, free.axis + kSymmetricTolerance) << pelvis.what;
    EXPECT_LE(sym.joint_rms, free.joint_rms + kSymmetricJointTolerance) << pelvis.what;
    EXPECT_TRUE(sym.all_converged) << pelvis.what;
    std::string problems;
    for (const std::string& p : judged.problems) problems += p + "; ";
    EXPECT_TRUE(judged.plausible()) << pelvis.what << ": " << problems;
  }
}

// On an asymmetric performer --symmetric fits one mirrored set of axes to both sides: each lands
// between the two sides' truths, so it costs up to the left-right difference (segments +-10 % per
// side differ by up to 20 %: tens of millimetres at the ankles), and the chains' RMS rises with it.
TEST(Calibration, SymmetricOnAnAsymmetricPerformerLandsBetweenTheSides) {
  const SyntheticSessionOptions so = Session(5, 0.2 * kMm);
  const SyntheticSession s = MakeSyntheticSession(KinematicModel::Db(), so);
  CalibrationOptions o = Options(so, s);
  o.axes.symmetric = true;
  const PerformerModel est = CalibrateSession(s, o);
  const Accuracy a = Measure(est, s);
  const KinematicModel& t = s.truth.kinematics;
  double worst_excess = 0.0, worst_half = 0.0, worst_free = 0.0;
  for (int j = 0; j < t.num_joints(); ++j) {
    const std::string& name = t.joint(j).name;
    if (!t.joint(j).mocap || name.rfind("l_", 0) != 0) continue;
    const int r = t.JointIndex("r_" + name.substr(2));
    const Eigen::Vector3d mirrored(t.joint(r).q_B.x(), -t.joint(r).q_B.y(), t.joint(r).q_B.z());
    const double half = 0.5 * (t.joint(j).q_B - mirrored).norm();
    const double err = std::max((est.kinematics.joint(j).q_B - t.joint(j).q_B).norm(),
                                (est.kinematics.joint(r).q_B - t.joint(r).q_B).norm());
    worst_half = std::max(worst_half, half);
    worst_excess = std::max(worst_excess, err - 2.0 * half);
  }
  o.axes.symmetric = false;
  const Accuracy free = Measure(CalibrateSession(s, o), s);
  worst_free = free.axis;
  std::printf("asymmetric performer with --symmetric: worst axis %.3f mm (%s), half the worst left-right difference "
              "%.3f mm, joint RMS %.3f deg, worst chain RMS %.3f mm; without: worst axis %.3f mm, joint RMS %.3f deg, "
              "worst chain RMS %.3f mm\n",
              a.axis / kMm, a.worst_joint.c_str(), worst_half / kMm, a.joint_rms / kDeg, a.worst_chain_rms / kMm,
              worst_free / kMm, free.joint_rms / kDeg, free.worst_chain_rms / kMm);
  // each axis lands between the side's truth and the other side's mirrored truth
  EXPECT_LT(worst_excess, kSymmetricBetweenTolerance);
  EXPECT_LT(worst_free, kAxisTarget);
}

TEST(Calibration, AChainTheTrialNeverMovesIsNamedWithTheMissingMotion) {
  const KinematicModel db = KinematicModel::Db();
  const PerformerModel truth = MakeSyntheticPerformer(db, RandomPerformerShape(db, 4));
  SyntheticTrialOptions zo;
  zo.motion = SyntheticMotion::kZero;
  zo.seconds = 2.0;
  zo.rate_hz = kTestRate;
  const SyntheticTrial zero = MakeSyntheticTrial(truth, zo);
  SyntheticTrialOptions ro;
  ro.motion = SyntheticMotion::kRom;
  ro.seconds = 12.0;
  ro.rate_hz = kTestRate;
  ro.held_joints = {"l_shoulder_flex", "l_shoulder_abd", "l_shoulder_rot", "l_elbow"};
  const SyntheticTrial still_arm = MakeSyntheticTrial(truth, ro);
  const LabelledMarkers lm = LabelsFromModel(truth, zero.markers, "LSHO", "RSHO");
  try {
    Calibrate(db, zero.markers, lm, still_arm.markers, lm, CalibrationOptions{});
    FAIL() << "a ROM trial without left-arm motion calibrated";
  } catch (const CalibrationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("left_arm never moves"), std::string::npos) << what;
    EXPECT_NE(what.find("shoulder abduction"), std::string::npos) << what;
    EXPECT_NE(what.find("elbow flexion"), std::string::npos) << what;
  }
  // the arm moves but the elbow never bends
  ro.held_joints = {"r_elbow"};
  const SyntheticTrial straight_elbow = MakeSyntheticTrial(truth, ro);
  try {
    Calibrate(db, zero.markers, lm, straight_elbow.markers, lm, CalibrationOptions{});
    FAIL() << "a ROM trial without right elbow flexion calibrated";
  } catch (const CalibrationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("right_arm"), std::string::npos) << what;
    EXPECT_NE(what.find("r_elbow"), std::string::npos) << what;
    EXPECT_NE(what.find("lacks elbow flexion"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace mimic
