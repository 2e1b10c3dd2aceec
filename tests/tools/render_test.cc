// mimic-render end to end: a short clip of the bundled synthetic dance, converted with mimic-convert,
// rendered to H.264 MP4; ffprobe gives its frames and size and a frame decoded by ffmpeg shows DB
// and the markers where they should be; a recording renders the plant beside the performer; bad
// input (a CSV of other columns, no ffmpeg, no offscreen GL) gives a message saying what to do and
// never leaves a video or a temporary file behind.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/capture/c3d_writer.h"
#include "core/capture/capture_file.h"
#include "core/kinematics/kinematic_model.h"
#include "tools/record_format.h"
#include "tools/record_topics.h"

namespace {

namespace fs = std::filesystem;

const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin";
const std::string kSynthetic = std::string(MIMIC_BINARY_DIR) + "/data/synthetic";
constexpr int kWidth = 640, kHeight = 480;
constexpr int kClipFrames = 40;  // trial frames converted and rendered

struct ShellResult {
  int status = -1;
  std::string out;  // stdout and stderr
};

ShellResult Shell(const std::string& cmd) {
  ShellResult r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

bool HaveProgram(const std::string& name) { return Shell("command -v " + name).status == 0; }

/// Files in `dir` other than `keep`.
std::vector<std::string> FilesExcept(const fs::path& dir, const std::vector<std::string>& keep) {
  std::vector<std::string> extra;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (std::find(keep.begin(), keep.end(), name) == keep.end()) extra.push_back(name);
  }
  return extra;
}

struct Probe {
  std::string codec;
  int width = 0, height = 0, frames = 0;
};

Probe ProbeVideo(const std::string& path) {
  const ShellResult r = Shell("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                      "stream=codec_name,width,height,nb_read_frames -of default=noprint_wrappers=1 '" + path + "'");
  Probe p;
  std::istringstream in(r.out);
  std::string line;
  while (std::getline(in, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    if (k == "codec_name") p.codec = v;
    if (k == "width") p.width = std::atoi(v.c_str());
    if (k == "height") p.height = std::atoi(v.c_str());
    if (k == "nb_read_frames") p.frames = std::atoi(v.c_str());
  }
  return p;
}

/// Frame `n` of a video as RGB, the top row first (empty on failure).
std::vector<unsigned char> DecodeFrame(const std::string& video, int n, const fs::path& dir) {
  const std::string raw = (dir / "frame.rgb").string();
  const ShellResult r = Shell("ffmpeg -v error -y -i '" + video + "' -vf 'select=eq(n\\," + std::to_string(n) +
                      ")' -frames:v 1 -f rawvideo -pix_fmt rgb24 '" + raw + "'");
  if (r.status != 0) return {};
  std::ifstream in(raw, std::ios::binary);
  std::vector<unsigned char> px((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(raw);
  return px;
}

/// Counts of pixel kinds in the rectangle [x0, x1) x [y0, y1) (fractions of the width and height).
struct Region {
  int pixels = 0, unlike_background = 0, green = 0, red = 0, blue = 0, orange = 0, grey_light = 0;
};

Region Inspect(const std::vector<unsigned char>& px, double x0, double x1, double y0, double y1) {
  Region r;
  // the background: the top-right corner (behind the robot, above the floor; the text is on the left)
  const size_t corner = 3 * (static_cast<size_t>(kWidth) - 1);
  const int b0 = px[corner], b1 = px[corner + 1], b2 = px[corner + 2];
  for (int y = static_cast<int>(y0 * kHeight); y < static_cast<int>(y1 * kHeight); ++y) {
    for (int x = static_cast<int>(x0 * kWidth); x < static_cast<int>(x1 * kWidth); ++x) {
      const unsigned char* p = &px[3 * (static_cast<size_t>(y) * kWidth + x)];
      const int R = p[0], G = p[1], B = p[2];
      ++r.pixels;
      if (std::abs(R - b0) + std::abs(G - b1) + std::abs(B - b2) > 60) ++r.unlike_background;
      if (G > R + 50 && G > B + 50) ++r.green;
      if (R > G + 100 && R > B + 100) ++r.red;
      if (B > R + 60 && B > G + 30) ++r.blue;
      if (R > B + 80 && R > G + 20) ++r.orange;
      if (R > 110 && std::abs(R - G) < 25 && B >= R - 10 && B - R < 40) ++r.grey_light;
    }
  }
  return r;
}

class RenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("mimic_render_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // the first frames of the bundled dance, converted as a user would
    mimic::MarkerTrial trial = mimic::ReadCaptureFile(kSynthetic + "/dance.c3d");
    trial.frames.resize(kClipFrames);
    rate_ = trial.rate_hz;
    first_frame_ = trial.first_frame;
    mimic::WriteC3d(trial, (dir_ / "clip.c3d").string());
    convert_ = Shell(kBin + "/mimic-convert --model " + kSynthetic + "/performer.yaml --in " + (dir_ / "clip.c3d").string() +
                     " --out " + (dir_ / "joints.csv").string());
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  void SetUp() override {
    if (!fs::exists(kBin + "/mimic-render")) GTEST_SKIP() << kBin << "/mimic-render not built (it needs libosmesa6-dev)";
    if (!HaveProgram("ffmpeg") || !HaveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg and ffprobe needed (apt-get install ffmpeg)";
    ASSERT_EQ(convert_.status, 0) << convert_.out;
  }

  std::string RenderCommand(const std::string& extra) const {
    return kBin + "/mimic-render --model " + kSynthetic + "/performer.yaml --trial " + (dir_ / "clip.c3d").string() +
           " --joints " + (dir_ / "joints.csv").string() + " " + extra;
  }

  static inline fs::path dir_;
  static inline double rate_ = 0;
  static inline int first_frame_ = 1;
  static inline ShellResult convert_;
};

TEST_F(RenderTest, RendersTheClipWithDbAndTheMarkers) {
  const std::string video = (dir_ / "dance.mp4").string();
  const ShellResult r = Shell(RenderCommand("--out " + video + " --fps 30"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("frames/s"), std::string::npos) << r.out;

  // real time at 30 fps: a frame every 1/30 s over the clip's (kClipFrames - 1) / rate seconds
  const int expected = static_cast<int>(std::floor((kClipFrames - 1) / rate_ * 30 + 1e-9)) + 1;
  const Probe p = ProbeVideo(video);
  EXPECT_EQ(p.codec, "h264");
  EXPECT_EQ(p.width, kWidth);
  EXPECT_EQ(p.height, kHeight);
  EXPECT_EQ(p.frames, expected);

  const std::vector<unsigned char> px = DecodeFrame(video, expected / 2, dir_);
  ASSERT_EQ(px.size(), 3u * kWidth * kHeight);
  // DB stands in the middle of the frame: its light grey body, not the background
  const Region middle = Inspect(px, 0.42, 0.58, 0.25, 0.6);
  EXPECT_GT(middle.unlike_background, middle.pixels / 3);
  EXPECT_GT(middle.grey_light, middle.pixels / 10);
  // the measured markers, green: the synthetic performer's model fits its trial to 0.01 mm
  const Region body = Inspect(px, 0.2, 0.8, 0.05, 0.95);
  EXPECT_GT(body.green, 50);
  EXPECT_EQ(body.red, 0);
  // the top-right corner is background
  const Region corner = Inspect(px, 0.85, 1.0, 0.0, 0.15);
  EXPECT_LT(corner.unlike_background, corner.pixels / 20);
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv", "dance.mp4"}), std::vector<std::string>{});
  fs::remove(video);
}

TEST_F(RenderTest, MarkersFarFromTheModelsPredictionAreRed) {
  // the joints CSV with both elbows bent 0.6 rad more than the trial: the forearm and hand markers
  // are then centimetres from the model's prediction (red), and the predicted ones show (blue)
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  std::ifstream in(dir_ / "joints.csv");
  std::ofstream out(dir_ / "bent.csv");
  std::string line;
  std::getline(in, line);
  out << line << "\n";
  const int l = 8 + db.JointIndex("l_elbow"), r = 8 + db.JointIndex("r_elbow");
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    f[l] = std::to_string(std::stod(f[l]) + 0.6);
    f[r] = std::to_string(std::stod(f[r]) + 0.6);
    for (size_t k = 0; k < f.size(); ++k) out << (k ? "," : "") << f[k];
    out << "\n";
  }
  out.close();
  const std::string video = (dir_ / "bent.mp4").string();
  const ShellResult run = Shell(kBin + "/mimic-render --model " + kSynthetic + "/performer.yaml --trial " +
                                (dir_ / "clip.c3d").string() + " --joints " + (dir_ / "bent.csv").string() + " --out " + video);
  ASSERT_EQ(run.status, 0) << run.out;
  const std::vector<unsigned char> px = DecodeFrame(video, 3, dir_);
  ASSERT_EQ(px.size(), 3u * kWidth * kHeight);
  const Region body = Inspect(px, 0.2, 0.8, 0.05, 0.95);
  EXPECT_GT(body.red, 30);
  EXPECT_GT(body.blue, 30);
  EXPECT_GT(body.green, 30);  // the rest of the body still fits
  fs::remove(video);
  fs::remove(dir_ / "bent.csv");
}

TEST_F(RenderTest, SideBySideShowsThePerformerBesideDb) {
  const std::string video = (dir_ / "side.mp4").string();
  const ShellResult r = Shell(RenderCommand("--out " + video + " --layout side --width 800 --height 600"));
  ASSERT_EQ(r.status, 0) << r.out;
  const Probe p = ProbeVideo(video);
  EXPECT_EQ(p.width, 800);
  EXPECT_EQ(p.height, 600);
  // the trial's rate is above 60 Hz: 30 fps
  EXPECT_EQ(p.frames, static_cast<int>(std::floor((kClipFrames - 1) / rate_ * 30 + 1e-9)) + 1);
  fs::remove(video);
}

TEST_F(RenderTest, ACsvOfOtherColumnsIsNamedAndNothingIsWritten) {
  // the joints CSV with one joint column renamed
  std::ifstream in(dir_ / "joints.csv");
  std::string header;
  std::getline(in, header);
  const std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string joint = mimic::KinematicModel::Db().joint(5).name;
  const size_t at = header.find("," + joint + ",");
  ASSERT_NE(at, std::string::npos) << header;
  header.replace(at + 1, joint.size(), "wrist_twist");
  {
    std::ofstream out(dir_ / "other.csv");
    out << header << "\n" << rest;
  }
  const std::string video = (dir_ / "bad.mp4").string();
  const ShellResult r = Shell(kBin + "/mimic-render --model " + kSynthetic + "/performer.yaml --trial " + (dir_ / "clip.c3d").string() +
                      " --joints " + (dir_ / "other.csv").string() + " --out " + video);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("other.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrist_twist"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(joint), std::string::npos) << r.out;
  fs::remove(dir_ / "other.csv");
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv"}), std::vector<std::string>{});
}

TEST_F(RenderTest, ACsvWithAJointMissingNamesTheColumn) {
  // the last joint's column gone from the header and every row
  std::ifstream in(dir_ / "joints.csv");
  std::ofstream out(dir_ / "short.csv");
  for (std::string line; std::getline(in, line);) out << line.substr(0, line.rfind(',')) << "\n";
  out.close();
  const std::string last = mimic::KinematicModel::Db().joint(mimic::KinematicModel::Db().num_joints() - 1).name;
  const ShellResult r = Shell(kBin + "/mimic-render --model " + kSynthetic + "/performer.yaml --trial " + (dir_ / "clip.c3d").string() +
                              " --joints " + (dir_ / "short.csv").string() + " --out " + (dir_ / "short.mp4").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("short.csv:1: header column 38 is '(nothing)', expected '" + last + "'"), std::string::npos) << r.out;
  fs::remove(dir_ / "short.csv");
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv"}), std::vector<std::string>{});
}

TEST_F(RenderTest, WithoutFfmpegItSaysHowToInstallIt) {
  const fs::path empty = dir_ / "no-programs";
  fs::create_directories(empty);
  const std::string video = (dir_ / "none.mp4").string();
  const ShellResult r = Shell("PATH=" + empty.string() + " " + RenderCommand("--out " + video));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("ffmpeg not found"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("apt-get install ffmpeg"), std::string::npos) << r.out;
  fs::remove(empty);
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv"}), std::vector<std::string>{});
}

TEST_F(RenderTest, AFailingEncoderLeavesNoVideo) {
  // an "ffmpeg" that reads a little and fails: the render stops, nothing is renamed into place
  const fs::path bin = dir_ / "fake-bin";
  fs::create_directories(bin);
  {
    std::ofstream f(bin / "ffmpeg");
    f << "#!/bin/sh\nhead -c 100000 > /dev/null\necho 'encoder broke' >&2\nexit 1\n";
  }
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  const std::string video = (dir_ / "broken.mp4").string();
  const ShellResult r = Shell("PATH=" + bin.string() + ":/usr/bin:/bin " + RenderCommand("--out " + video));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("encoder broke"), std::string::npos) << r.out;
  fs::remove_all(bin);
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv"}), std::vector<std::string>{});
}

TEST_F(RenderTest, WithoutOffscreenGlItNamesTheBackendsTried) {
  // Mesa limited to OpenGL 1.1: below what MuJoCo's renderer needs, through EGL and OSMesa alike
  const std::string video = (dir_ / "nogl.mp4").string();
  const ShellResult r = Shell("MESA_GL_VERSION_OVERRIDE=1.1 " + RenderCommand("--out " + video));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("OSMesa"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("EGL"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("OpenGL version 1.5 or higher required"), std::string::npos) << r.out;
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv"}), std::vector<std::string>{});
}

TEST_F(RenderTest, AMissingGlLibraryIsAMessageNotALoaderFailure) {
  // mimic-render loads its GL at run time: it starts without libOSMesa and libEGL
  const ShellResult ldd = Shell("ldd " + kBin + "/mimic-render");
  ASSERT_EQ(ldd.status, 0) << ldd.out;
  EXPECT_EQ(ldd.out.find("libOSMesa"), std::string::npos) << ldd.out;
  EXPECT_EQ(ldd.out.find("libEGL"), std::string::npos) << ldd.out;
  // both libraries unloadable (an empty file over each, in a mount namespace of its own)
  const ShellResult lib = Shell("for l in libOSMesa.so.8 libEGL.so.1; do p=$(ldconfig -p | awk -v l=$l '$1 == l { print $NF; exit }'); "
                                "[ -n \"$p\" ] || exit 1; echo \"$p\"; done");
  if (lib.status != 0) GTEST_SKIP() << "libOSMesa.so.8 or libEGL.so.1 not installed: " << lib.out;
  std::istringstream paths(lib.out);
  std::string osmesa, egl;
  paths >> osmesa >> egl;
  if (Shell("unshare -m sh -c 'mount --bind /dev/null " + osmesa + "'").status != 0) {
    GTEST_SKIP() << "no mount namespace here (unshare -m needs root)";
  }
  const std::string video = (dir_ / "nolib.mp4").string();
  for (const std::string backend : {"osmesa", "auto"}) {
    const ShellResult r = Shell("unshare -m sh -c 'mount --bind /dev/null " + osmesa + " && mount --bind /dev/null " + egl + " && " +
                                RenderCommand("--out " + video + " --backend " + backend) + "'");
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("no offscreen GL: OSMesa: libOSMesa.so.8 cannot be loaded"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("apt-get install libosmesa6"), std::string::npos) << r.out;
    if (backend == "auto") EXPECT_NE(r.out.find("EGL: libEGL.so.1 cannot be loaded"), std::string::npos) << r.out;
  }
  EXPECT_EQ(FilesExcept(dir_, {"clip.c3d", "joints.csv"}), std::vector<std::string>{});
}

TEST_F(RenderTest, EglAndOsMesaRenderTheSameFrame) {
  // both backends (Mesa's software renderer behind each here, or a GPU's behind EGL): the same
  // scene, so the same picture up to the rasteriser's and the encoder's rounding
  std::vector<std::vector<unsigned char>> frames;
  for (const std::string backend : {"osmesa", "egl"}) {
    const std::string video = (dir_ / (backend + ".mp4")).string();
    const ShellResult r = Shell(RenderCommand("--out " + video + " --backend " + backend));
    if (backend == "egl" && r.status == 1 && r.out.find("no offscreen GL: EGL") != std::string::npos) {
      GTEST_SKIP() << "EGL gives no context here: " << r.out;
    }
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("GL: " + std::string(backend == "egl" ? "EGL" : "OSMesa")), std::string::npos) << r.out;
    frames.push_back(DecodeFrame(video, 5, dir_));
    ASSERT_EQ(frames.back().size(), 3u * kWidth * kHeight);
    fs::remove(video);
  }
  size_t differ = 0;
  for (size_t i = 0; i < frames[0].size(); ++i) differ += std::abs(frames[0][i] - frames[1][i]) > 24;
  EXPECT_LT(differ, frames[0].size() / 100) << differ << " of " << frames[0].size() << " bytes differ";
}

TEST_F(RenderTest, ARecordingShowsThePlantBesideThePerformer) {
  // 2 s: the performer raises both arms sideways (shoulder abduction), the plant stays at zero
  namespace msg = mimic_msgs::msg;
  namespace rec = mimic::tools::recording;
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  mimic::tools::CdrCodec<mimic::nodes::BodyPoseTopic> poses;
  mimic::tools::CdrCodec<mimic::nodes::PlantStateTopic> plants;
  const std::string path = (dir_ / "run.mrec").string();
  {
    rec::RecordingWriter w(path, false);
    w.WriteSession({1, 2, 0, "shm", "host", "test"});
    w.WriteChannel({1, "mimic/body_pose", poses.type_name(), rec::kCdrEncoding, ""});
    w.WriteChannel({2, "mimic/plant_state", plants.type_name(), rec::kCdrEncoding, ""});
    auto pose = std::make_unique<msg::BodyPose>();
    auto plant = std::make_unique<msg::PlantState>();
    const int64_t t0 = 1'000'000'000'000;
    for (int k = 0; k <= 200; ++k) {
      const int64_t t = t0 + k * 10'000'000;
      pose->seq(k);
      pose->stamps().capture_ns(t);
      pose->status(msg::POSE_OK);
      pose->num_joints(db.num_joints());
      for (int j = 0; j < db.num_joints(); ++j) {
        const mimic::Joint& J = db.joint(j);
        const bool abduct = J.name == "l_shoulder_abd" || J.name == "r_shoulder_abd";
        // most of the way to the limit away from the body
        pose->joint_angles()[j] = abduct ? 0.8 * (std::abs(J.upper) > std::abs(J.lower) ? J.upper : J.lower) : 0.0;
      }
      w.WriteSample(1, t, poses.Serialize(*pose));
      plant->seq(k);
      plant->tick_ns(t);
      plant->num_joints(db.num_joints());
      plant->stamps().capture_ns(t - 5'000'000);
      for (int j = 0; j < db.num_joints(); ++j) plant->position()[j] = 0.0;
      w.WriteSample(2, t, plants.Serialize(*plant));
    }
  }
  const std::string video = (dir_ / "run.mp4").string();
  const ShellResult r = Shell(kBin + "/mimic-render --recording " + path + " --out " + video);
  ASSERT_EQ(r.status, 0) << r.out;
  const Probe p = ProbeVideo(video);
  EXPECT_EQ(p.frames, 61);  // 2 s at 30 fps
  const std::vector<unsigned char> px = DecodeFrame(video, 30, dir_);
  ASSERT_EQ(px.size(), 3u * kWidth * kHeight);
  // the performer's DB (orange) on the left, the plant's (grey) on the right: their legs (the
  // performer's raised arms reach across the middle)
  const Region left = Inspect(px, 0.15, 0.5, 0.5, 0.9), right = Inspect(px, 0.55, 0.95, 0.5, 0.9);
  EXPECT_GT(left.orange, 1000);
  EXPECT_LT(right.orange, 100);
  EXPECT_GT(right.grey_light, 1000);
  fs::remove(path);
  fs::remove(video);
}

}  // namespace
