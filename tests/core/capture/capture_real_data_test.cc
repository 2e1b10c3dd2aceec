// Every real recording in the shared folder (../shared/data/mocap, or $MIMIC_DATA_DIR/mocap) is
// read and checked against the facts its folder README states: frames, first frame, rate, label
// count, units, processor and storage, analog samples per frame, the share of samples not seen,
// the markers never seen, and exactly which warnings the reader gives. The files are never copied
// into the repository; without the folder these tests skip.
//
// The deliberately broken files are all readable by a robust reader, each with a warning:
//  * btk/badParameterOffset.c3d: ANALOG:UNITS declares more data than its record holds; it is
//    dropped, the POINT group is intact (and POINT:SCALE disagrees with the header: float data
//    either way).
//  * btk/parameterOverflow.c3d: the parameter records run past the declared 46 blocks; the walk is
//    bounded by the data section instead, so nothing is lost.
//  * c3d_org/sample18/bad_parameter_section.c3d: the section turns into garbage inside
//    EVENT:LABELS, after the POINT group; the walk stops there.
//  * optotrak_ezc3d/Optotrak.c3d: 1149 frames declared, 29 present; those 29 are read.
// None of them loses a point sample, so an error would throw away good data.

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "core/capture/c3d_reader.h"
#include "core/capture/capture_file.h"
#include "core/capture/trc_reader.h"
#include "tests/core/capture/capture_test_util.h"

namespace mimic {
namespace {

using testing::Warnings;

/// The READMEs give the share of samples not seen to one decimal.
constexpr double kMissingPercentTol = 0.051;

struct Expected {
  const char* path;  ///< relative to the mocap folder
  int frames;
  int first_frame;
  double rate_hz;
  int labels;
  const char* units;  ///< MarkerTrial::units_in_file
  const char* processor;
  const char* storage;
  int analog;
  double missing_percent;
  std::vector<std::string> warnings;     ///< one substring per warning, in order; empty = clean
  std::vector<std::string> never_seen;   ///< labels never seen in any frame
};

const std::vector<Expected>& Table() {
  static const std::vector<Expected> table = {
      // btk/
      {"btk/badParameterOffset.c3d", 111, 1, 250, 41, "mm", "intel", "float", 0, 4.9,
       {"ANALOG:UNITS at byte 769 has a type, dimensions or data size that do not fit",
        "POINT:SCALE is -0.01 but the header scale (words 7-8) is -1"},
       {"Point   40", "Point   41"}},
      {"btk/parameterOverflow.c3d", 101, 1, 100, 142, "mm", "dec", "float", 36, 83.6,
       {"past the 46 blocks", "11996 point samples with a valid residual lay exactly at (0, 0, 0)"},
       {"LFHD", "RFHD", "LBHD", "RBHD", "C7", "T10", "CLAV", "STRN", "LBAK", "RBAK", "LSHO", "LUPA"}},
      // c3d_org/
      {"c3d_org/sample00_codamotion/codamotion_gaitwands_19970212.c3d", 512, 1, 200, 24, "mm", "intel",
       "float", 32, 0.7, {}, {}},
      {"c3d_org/sample00_motion_analysis/Sample_Jump2.c3d", 264, 1, 120, 51, "mm", "intel", "float", 80,
       0.0, {"duplicate labels: RKNE, RANK, LKNE, LANK"}, {}},
      {"c3d_org/sample01/Eb015pi.c3d", 450, 1, 50, 26, "mm", "intel", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample01/Eb015pr.c3d", 450, 1, 50, 26, "mm", "intel", "float", 64, 1.9, {}, {}},
      {"c3d_org/sample01/Eb015si.c3d", 450, 1, 50, 26, "mm", "mips", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample01/Eb015sr.c3d", 450, 1, 50, 26, "mm", "mips", "float", 64, 1.9, {}, {}},
      {"c3d_org/sample01/Eb015vi.c3d", 450, 1, 50, 26, "mm", "dec", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample01/Eb015vr.c3d", 450, 1, 50, 26, "mm", "dec", "float", 64, 1.9, {}, {}},
      {"c3d_org/sample02/dec_int.c3d", 89, 1, 50, 36, "mm", "dec", "int16", 64, 7.1, {}, {}},
      {"c3d_org/sample02/dec_real.c3d", 89, 1, 50, 36, "mm", "dec", "float", 64, 7.1, {}, {}},
      {"c3d_org/sample02/pc_int.c3d", 89, 1, 50, 36, "mm", "intel", "int16", 64, 7.1, {}, {}},
      {"c3d_org/sample02/pc_real.c3d", 89, 1, 50, 36, "mm", "intel", "float", 64, 7.1, {}, {}},
      {"c3d_org/sample02/sgi_int.c3d", 89, 1, 50, 36, "mm", "mips", "int16", 64, 7.1,
       {"POINT:LABELS at byte 4909 has an offset to the next record (16129)"}, {}},
      {"c3d_org/sample02/sgi_real.c3d", 89, 1, 50, 36, "mm", "mips", "float", 64, 7.1,
       {"POINT:LABELS at byte 4909 has an offset to the next record (16129)"}, {}},
      {"c3d_org/sample03/gait-pig-nz.c3d", 301, 300, 120, 85, "mm", "intel", "float", 270, 7.8, {},
       {"*5", "*10"}},
      {"c3d_org/sample03/gait-raw.c3d", 142, 1, 50, 27, "mm", "dec", "int16", 480, 54.5, {},
       {"LKD1", "LKD2", "LHEE", "LMAK", "RKD1", "RKD2", "RHEE", "RMAK", "LSHO", "LELB", "LWRI", "RSHO"}},
      {"c3d_org/sample06/MACsample.c3d", 180, 1, 60, 33, "mm", "mips", "int16", 272, 60.0,
       {"POINT:SCALE is 0.0215412 but the header scale (words 7-8) is 0.0551136; used the header's",
        "duplicate labels"},
       {"RKNE", "RANK", "LKNE", "LANK"}},
      {"c3d_org/sample08/TESTAPI.c3d", 450, 1, 50, 26, "mm", "intel", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample08/TESTBPI.c3d", 450, 1, 50, 26, "mm", "intel", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample08/TESTCPI.c3d", 450, 1, 50, 26, "mm", "intel", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample08/TESTDPI.c3d", 450, 1, 50, 26, "mm", "intel", "int16", 64, 1.9, {}, {}},
      {"c3d_org/sample16/golf.c3d", 137, 1, 200, 21, "", "intel", "float", 0, 100.0,
       {"POINT:UNITS is absent; assumed mm"}, {"2000", "2001", "2011"}},
      {"c3d_org/sample18/bad_parameter_section.c3d", 332, 1, 120, 45, "mm", "intel", "int16", 320, 40.5,
       {"EVENT:LABELS at byte 5052 has a type, dimensions or data size that do not fit",
        "EVENT:LABELS at byte 5052 has a bad offset to the next record (199); stopped"},
       {"P3", "P5", "P7", "P13", "P15", "P17", "P19", "P20", "P21", "P22", "P33", "P34"}},
      {"c3d_org/sample20/phasespace_sample.c3d", 701, 1, 30, 40, "", "intel", "float", 0, 4.6,
       {"no parameters", "POINT:UNITS is absent", "POINT:LABELS is absent; named the 40 points"},
       {"Point40"}},
      {"c3d_org/sample21/sample21.c3d", 574, 1, 60, 14, "mm", "dec", "int16", 204, 0.0,
       {"duplicate labels"}, {}},
      {"c3d_org/sample33/bigparlove.c3d", 323, 1, 200, 205, "mm", "intel", "float", 150, 2.7,
       {"parameters appear more than once (PROCESSING:", "646 point samples with a valid residual lay exactly"},
       {"ORIGINGlobal", "ORIGINVGlobal"}},
      // cmu/
      {"cmu/01_01.c3d", 2751, 40, 120, 42, "mm", "intel", "float", 0, 2.4, {}, {}},
      {"cmu/02_05.c3d", 1854, 1, 120, 41, "mm", "intel", "float", 0, 0.0, {}, {}},
      {"cmu/135_02.c3d", 5202, 1, 120, 41, "mm", "intel", "float", 0, 0.0, {}, {}},
      {"cmu/85_02.c3d", 810, 1, 120, 41, "mm", "intel", "float", 0, 0.0, {}, {}},
      {"cmu/85_12.c3d", 4499, 1, 120, 41, "mm", "intel", "float", 0, 0.0, {}, {}},
      {"cmu/cmu_dribble_shoot_basketball.c3d", 494, 187, 120, 41, "mm", "dec", "int16", 0, 0.0, {}, {}},
      // ezc3d_testfiles/
      {"ezc3d_testfiles/BTS.c3d", 675, 1, 100, 22, "mm", "intel", "float", 440, 51.6, {}, {}},
      {"ezc3d_testfiles/read_NOTworking2.c3d", 670, 0, 25, 23, "mm", "dec", "int16", 0, 0.0,
       {"POINT:DATA_START is 0 but header word 9 is 5"}, {}},
      // hdm05/, nimblephysics/, optotrak_ezc3d/, vicon_nexus_pycgm/
      {"hdm05/HDM_bd_05-01_01_120.c3d", 5920, 1, 120, 44, "mm", "intel", "float", 0, 0.0, {}, {}},
      {"nimblephysics/nick_freeform_001.c3d", 1101, 1, 120, 53, "mm", "intel", "float", 0, 6.6, {},
       {"Nick01:CLAV"}},
      {"optotrak_ezc3d/Optotrak.c3d", 29, 1, 30, 54, "mm", "intel", "float", 0, 3.8,
       {"1149 frames are declared but the file (28640 bytes) holds only 29"}, {"Marker_52", "Marker_53"}},
      {"vicon_nexus_pycgm/59993_Frame_Static.c3d", 371, 1, 100, 189, "mm", "intel", "float", 0, 0.5, {}, {}},
      {"vicon_nexus_pycgm/Test_Movement_trial.c3d", 323, 695, 120, 239, "mm", "intel", "float", 621, 3.5,
       {}, {}},
      {"vicon_nexus_pycgm/Test_Static_trial.c3d", 498, 1, 120, 179, "mm", "intel", "float", 621, 0.6, {},
       {}},
      // opensim/ (TRC)
      {"opensim/gait2354/subject01_static.trc", 300, 1, 60, 49, "mm", "text", "text", 0, 0.0, {}, {}},
      {"opensim/gait2354/subject01_walk1.trc", 151, 1, 60, 41, "mm", "text", "text", 0, 0.0, {}, {}},
      {"opensim/hamner/subject02_static.trc", 300, 1, 60, 49, "mm", "text", "text", 0, 0.0, {}, {}},
      {"opensim/hamner/subject02_running.trc", 600, 1, 60, 41, "mm", "text", "text", 0, 0.0, {}, {}},
      {"opensim/rajagopal/motion_capture_run.trc", 510, 23, 100, 42, "mm", "text", "text", 0, 0.0,
       {"OrigNumFrames is 128, fewer than the 510 rows"}, {}},
      {"opensim/rajagopal/motion_capture_walk.trc", 238, 1, 100, 41, "mm", "text", "text", 0, 0.0, {}, {}},
      {"opensim/rajagopal/static_walk_1.trc", 287, 1, 100, 64, "mm", "text", "text", 0, 0.0, {}, {}},
  };
  return table;
}

std::filesystem::path Mocap() {
  const std::optional<std::filesystem::path> dir = testing::MocapDir();
  return dir.value_or(std::filesystem::path());
}

#define SKIP_WITHOUT_DATA()                                                                     \
  if (!testing::MocapDir()) {                                                                   \
    GTEST_SKIP() << "the shared mocap folder (" MIMIC_SHARED_DATA_DIR                           \
                    "/mocap, or $MIMIC_DATA_DIR/mocap) is absent: real recordings not tested"; \
  }

double MissingPercent(const MarkerTrial& t) {
  long missing = 0, total = 0;
  for (int f = 0; f < t.num_frames(); ++f) {
    for (int m = 0; m < t.num_markers(); ++m, ++total) missing += t.visible(f, m) ? 0 : 1;
  }
  return total > 0 ? 100.0 * missing / total : 0.0;
}

TEST(CaptureRealData, EveryFileInTheFolderIsInTheTable) {
  SKIP_WITHOUT_DATA();
  std::set<std::string> expected;
  for (const Expected& e : Table()) expected.insert(e.path);
  for (const auto& entry : std::filesystem::recursive_directory_iterator(Mocap())) {
    std::string extension = entry.path().extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (extension != ".c3d" && extension != ".trc") continue;
    const std::string relative = std::filesystem::relative(entry.path(), Mocap()).generic_string();
    EXPECT_TRUE(expected.count(relative)) << relative << ": a new recording; add what its README states";
  }
  for (const std::string& path : expected) {
    EXPECT_TRUE(std::filesystem::exists(Mocap() / path)) << path << " is gone from the folder";
  }
}

TEST(CaptureRealData, EveryFileReadsAsItsReadmeStates) {
  SKIP_WITHOUT_DATA();
  for (const Expected& e : Table()) {
    SCOPED_TRACE(e.path);
    const std::filesystem::path path = Mocap() / e.path;
    if (!std::filesystem::exists(path)) continue;  // reported by EveryFileInTheFolderIsInTheTable
    MarkerTrial t;
    try {
      t = ReadCaptureFile(path.string());
    } catch (const CaptureFileError& error) {
      ADD_FAILURE() << error.what();
      continue;
    }
    EXPECT_EQ(t.num_frames(), e.frames);
    EXPECT_EQ(t.first_frame, e.first_frame);
    EXPECT_DOUBLE_EQ(t.rate_hz, e.rate_hz);
    EXPECT_EQ(t.num_markers(), e.labels);
    EXPECT_EQ(t.units_in_file, e.units);
    EXPECT_EQ(t.processor, e.processor);
    EXPECT_EQ(t.storage, e.storage);
    EXPECT_EQ(t.analog_samples_per_frame, e.analog);
    EXPECT_NEAR(MissingPercent(t), e.missing_percent, kMissingPercentTol);
    ASSERT_EQ(t.warnings.size(), e.warnings.size()) << Warnings(t);
    for (std::size_t i = 0; i < e.warnings.size(); ++i) {
      EXPECT_NE(t.warnings[i].find(e.warnings[i]), std::string::npos) << t.warnings[i];
    }
    for (const std::string& label : e.never_seen) {
      bool found = false;
      for (int m = 0; m < t.num_markers(); ++m) {
        if (t.labels[m] != label) continue;
        found = true;
        for (int f = 0; f < t.num_frames(); ++f) ASSERT_FALSE(t.visible(f, m)) << label << " frame " << f;
      }
      EXPECT_TRUE(found) << label;
    }
    // the samples seen are plausibly placed: the median within 3 m of the origin (model outputs
    // stored as points, such as joint moments in Nmm, may lie far beyond)
    std::vector<double> norms;
    for (const Eigen::Matrix3Xd& frame : t.frames) {
      for (int m = 0; m < frame.cols(); ++m) {
        if (frame.col(m).allFinite()) norms.push_back(frame.col(m).norm());
      }
    }
    if (!norms.empty()) {
      std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
      EXPECT_LT(norms[norms.size() / 2], 3.0);
    }
  }
}

/// The largest coordinate difference between two trials' seen markers (which must agree), m.
double MaxDifference(const MarkerTrial& a, const MarkerTrial& b) {
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.num_frames(), b.num_frames());
  double worst = 0;
  for (int f = 0; f < std::min(a.num_frames(), b.num_frames()); ++f) {
    for (int m = 0; m < a.num_markers(); ++m) {
      EXPECT_EQ(a.visible(f, m), b.visible(f, m)) << a.source << " " << b.source << " " << f << " " << m;
      if (a.visible(f, m) && b.visible(f, m)) {
        worst = std::max(worst, (a.frames[f].col(m) - b.frames[f].col(m)).cwiseAbs().maxCoeff());
      }
    }
  }
  return worst;
}

/// How many seen coordinates of two trials differ by more than `tol`.
int CountDifferent(const MarkerTrial& a, const MarkerTrial& b, double tol) {
  int count = 0;
  for (int f = 0; f < std::min(a.num_frames(), b.num_frames()); ++f) {
    for (int m = 0; m < std::min(a.num_markers(), b.num_markers()); ++m) {
      if (!a.visible(f, m) || !b.visible(f, m)) continue;
      count += ((a.frames[f].col(m) - b.frames[f].col(m)).array().abs() > tol).count();
    }
  }
  return static_cast<int>(count);
}

MarkerTrial ReadVariant(const std::string& folder, const std::string& name) {
  return ReadC3d((Mocap() / folder / name).string());
}

/// One float32 step of a mm coordinate below 4096 mm (2^-12 mm), in metres.
constexpr double kFloatRounding = 2.5e-7;

TEST(CaptureRealData, Eb015SixVariantsDecodeToTheSameCoordinates) {
  // the same trial as Intel, MIPS and DEC, each as int16 (scale 0.083333 mm) and as float
  SKIP_WITHOUT_DATA();
  const std::string folder = "c3d_org/sample01";
  const MarkerTrial pi = ReadVariant(folder, "Eb015pi.c3d");
  const MarkerTrial pr = ReadVariant(folder, "Eb015pr.c3d");
  for (const char* name : {"Eb015si.c3d", "Eb015vi.c3d"}) {
    EXPECT_EQ(MaxDifference(pi, ReadVariant(folder, name)), 0.0) << name;
  }
  for (const char* name : {"Eb015sr.c3d", "Eb015vr.c3d"}) {
    EXPECT_EQ(MaxDifference(pr, ReadVariant(folder, name)), 0.0) << name;
  }
  const double half_step = 0.5 * 0.083333e-3;
  EXPECT_LE(MaxDifference(pi, pr), half_step + kFloatRounding);
}

TEST(CaptureRealData, Sample02SixVariantsDecodeToTheSameCoordinates) {
  // Vicon 370 trial as pc/sgi/dec x int/real (int scale 0.28118 mm). The real files hold exactly
  // dec_int's values; pc_int and sgi_int (identical to each other) differ from dec_int by one
  // integer step in 59 of 8928 coordinates: their converter truncated where it should round.
  SKIP_WITHOUT_DATA();
  const std::string folder = "c3d_org/sample02";
  const MarkerTrial pc_int = ReadVariant(folder, "pc_int.c3d");
  const MarkerTrial dec_int = ReadVariant(folder, "dec_int.c3d");
  const MarkerTrial pc_real = ReadVariant(folder, "pc_real.c3d");
  EXPECT_EQ(MaxDifference(pc_int, ReadVariant(folder, "sgi_int.c3d")), 0.0);
  EXPECT_EQ(MaxDifference(pc_real, ReadVariant(folder, "sgi_real.c3d")), 0.0);
  EXPECT_EQ(MaxDifference(pc_real, ReadVariant(folder, "dec_real.c3d")), 0.0);
  EXPECT_LE(MaxDifference(dec_int, pc_real), kFloatRounding);
  const double step = 0.28118e-3;
  EXPECT_LE(MaxDifference(pc_int, dec_int), step + kFloatRounding);
  EXPECT_EQ(CountDifferent(pc_int, dec_int, 0.5 * step), 59);
}

TEST(CaptureRealData, MovedSectionsReadTheSameAsTheStandardLayout) {
  // c3d.org sample08: the same data as Eb015pi with the parameter and data sections moved
  SKIP_WITHOUT_DATA();
  const MarkerTrial reference = ReadC3d((Mocap() / "c3d_org/sample01/Eb015pi.c3d").string());
  for (const char* name : {"TESTAPI.c3d", "TESTBPI.c3d", "TESTCPI.c3d", "TESTDPI.c3d"}) {
    const MarkerTrial moved = ReadC3d((Mocap() / "c3d_org/sample08" / name).string());
    EXPECT_EQ(MaxDifference(reference, moved), 0.0) << name;
  }
}

TEST(CaptureRealData, YUpTrcFilesStandUpInTheZUpWorld) {
  SKIP_WITHOUT_DATA();
  for (const char* name : {"opensim/gait2354/subject01_static.trc", "opensim/hamner/subject02_static.trc",
                           "opensim/rajagopal/static_walk_1.trc"}) {
    const MarkerTrial t = ReadTrc((Mocap() / name).string(), {.y_up_to_z_up = true});
    double top = -1e9, bottom = 1e9;
    for (int m = 0; m < t.num_markers(); ++m) {
      if (!t.visible(0, m)) continue;
      top = std::max(top, t.frames[0](2, m));
      bottom = std::min(bottom, t.frames[0](2, m));
    }
    // a standing adult: feet near the floor, the highest marker at head or shoulder height
    EXPECT_GT(top, 1.3) << name;
    EXPECT_LT(top, 2.1) << name;
    EXPECT_GT(bottom, -0.1) << name;
    EXPECT_LT(bottom, 0.2) << name;
  }
}

}  // namespace
}  // namespace mimic
