#pragma once
/// Fidelity of a recording (mimic-record): the performer's series (mimic/body_pose: capture_ns and
/// the joint angles of every pose that is not POSE_FAILED), the robot's (mimic/plant_state: tick_ns
/// and the measured positions, from the first tick that applies a tracking command: the lead-in
/// before it, a planned move to the first pose, is not the performer's motion), the marker frames
/// (mimic/markers) with the ik's root pose of each, and the performer model (mimic/model's YAML or
/// a file), put through core/fidelity. Used by mimic-fidelity and mimic-report.
/// Header-only (tools/*.cc are each an executable).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "core/fidelity/fidelity.h"
#include "core/fidelity/marker_error.h"
#include "core/model/performer_model.h"
#include "nodes/joint_playback.h"
#include "tools/record_format.h"
#include "tools/record_topics.h"

namespace mimic::tools {

/// What a recording holds for fidelity.
struct RecordedFidelityInput {
  JointSeries performer;  ///< body poses: capture_ns, joint angles (DB order)
  JointSeries robot;      ///< plant states from the first tick applying a tracking command
  std::vector<PoseFrame> frames;  ///< marker frames that have a body pose (matched on capture_ns)
  std::string model_yaml;         ///< the first non-empty mimic/model YAML
  std::vector<std::string> marker_names;  ///< mimic/model's marker names: the order of the frames' markers
  struct Root {
    Eigen::Vector3d r = Eigen::Vector3d::Zero(), p = Eigen::Vector3d::Zero();
  };
  std::map<int64_t, Root> roots;  ///< the ik's root pose by capture_ns (for the joints CSV)
  /// With a PlaybackPerformer: the body poses' own angles (the trajectory that was played), at
  /// the same instants as `performer`; else empty.
  JointSeries played;
  // counts
  int64_t poses = 0, poses_failed = 0, poses_non_finite = 0, poses_wrong_size = 0;
  int64_t poses_lead_in = 0;  ///< with a PlaybackPerformer: the playback's lead-in poses, left out
  int64_t plant_states = 0, plant_lead_in = 0, plant_non_finite = 0;
  int64_t marker_frames = 0;
  uint64_t ignored_bytes = 0;
};

namespace record_fidelity_detail {

inline double Missing(double v) { return v < mimic_msgs::msg::MISSING_BELOW ? std::nan("") : v; }

}  // namespace record_fidelity_detail

/// A recording of a `--joints` playback (mimic-replayer --joints, nodes/joint_playback.h) of a
/// trajectory made from a performer's (e.g. mimic-feasible's optimum of it): the robot is then
/// compared with the performer's own trajectory. Body pose k showed the played clip's frame
/// playback.ClipFrame(k) (its lead-in poses, k < lead_in_frames(), are left out); the performer's
/// frame of the same index stands in for its angles, at its capture instant.
struct PlaybackPerformer {
  const nodes::JointPlaybackCore* playback = nullptr;  ///< the playback as it was configured
  const JointClip* performer = nullptr;                ///< the same frames as the played clip
};

/// Reads `path`. `num_joints`: DB's joints (30). Throws RecordingError for a file that is not a
/// recording and FidelityError when it lacks body poses or plant states.
inline RecordedFidelityInput ReadFidelityInput(const std::string& path, int num_joints,
                                               const PlaybackPerformer& playback = {}) {
  namespace rec = recording;
  namespace msg = mimic_msgs::msg;
  rec::RecordingReader reader(path);
  RecordedFidelityInput in;
  JointSeriesBuilder performer(num_joints), robot(num_joints), played(num_joints);
  std::map<uint16_t, std::string> channels;  // id -> type name, of the current session
  CdrCodec<nodes::BodyPoseTopic> pose_codec;
  CdrCodec<nodes::PlantStateTopic> plant_codec;
  CdrCodec<nodes::MarkersTopic> markers_codec;
  CdrCodec<nodes::ModelTopic> model_codec;
  const std::string pose_type = pose_codec.type_name(), plant_type = plant_codec.type_name();
  const std::string markers_type = markers_codec.type_name(), model_type = model_codec.type_name();
  auto pose = std::make_unique<msg::BodyPose>();
  auto plant = std::make_unique<msg::PlantState>();
  auto frame = std::make_unique<msg::MarkerFrame>();
  auto model = std::make_unique<msg::PerformerModel>();
  std::map<int64_t, Eigen::Matrix3Xd> markers;  // by capture_ns
  std::map<int64_t, PoseFrame> pose_frames;     // by capture_ns
  bool tracking_seen = false;
  std::vector<double> q(num_joints);

  rec::RecordKind kind;
  std::span<const uint8_t> body;
  while (reader.Next(&kind, &body)) {
    try {
      if (kind == rec::RecordKind::kSession) {
        channels.clear();
        continue;
      }
      if (kind == rec::RecordKind::kChannel) {
        const rec::Channel ch = rec::RecordingReader::DecodeChannel(body);
        // ROS 2 mangling ("mimic_msgs::msg::dds_::BodyPose_") named as the plain type
        std::string type = ch.type;
        if (const size_t at = type.find("dds_::"); at != std::string::npos) {
          type.erase(at, 6);
          if (!type.empty() && type.back() == '_') type.pop_back();
        }
        channels[ch.id] = type;
        continue;
      }
      const rec::Sample s = rec::RecordingReader::DecodeSample(body);
      const auto it = channels.find(s.channel);
      if (it == channels.end()) continue;
      const std::string& type = it->second;
      if (type == pose_type) {
        if (!pose_codec.Deserialize(s.payload, *pose)) continue;
        ++in.poses;
        if (pose->status() == msg::POSE_FAILED) {
          ++in.poses_failed;
          continue;
        }
        if (static_cast<int>(pose->num_joints()) != num_joints || pose->stamps().capture_ns() == 0) {
          ++in.poses_wrong_size;
          continue;
        }
        std::span<const double> angles(pose->joint_angles().data(), num_joints);
        if (playback.playback != nullptr) {
          const int64_t k = static_cast<int64_t>(pose->source_seq());
          if (k < playback.playback->lead_in_frames()) {
            ++in.poses_lead_in;
            continue;
          }
          angles = std::span<const double>(playback.performer->theta[playback.playback->ClipFrame(k)].data(), num_joints);
        }
        const int64_t non_finite = performer.non_finite();
        performer.Add(pose->stamps().capture_ns(), angles);
        if (performer.non_finite() > non_finite) {
          ++in.poses_non_finite;
          continue;
        }
        // the pose's own angles beside the performer's, at the same instants
        if (playback.playback != nullptr) {
          played.Add(pose->stamps().capture_ns(), std::span<const double>(pose->joint_angles().data(), num_joints));
        }
        PoseFrame& f = pose_frames[pose->stamps().capture_ns()];
        f.capture_ns = pose->stamps().capture_ns();
        f.r_world_B = Eigen::Map<const Eigen::Vector3d>(pose->r_world_body().data());
        f.p_world_B = Eigen::Map<const Eigen::Vector3d>(pose->p_world_body().data());
        f.ik_residual_median = pose->residual_median();
        in.roots[f.capture_ns] = {f.r_world_B, f.p_world_B};
      } else if (type == plant_type) {
        if (!plant_codec.Deserialize(s.payload, *plant)) continue;
        ++in.plant_states;
        if (static_cast<int>(plant->num_joints()) != num_joints) continue;
        // the lead-in: until the first tick that applies a tracking command
        if (!tracking_seen) tracking_seen = plant->stamps().capture_ns() != 0 && !plant->transition();
        if (!tracking_seen) {
          ++in.plant_lead_in;
          continue;
        }
        const int64_t non_finite = robot.non_finite();
        robot.Add(plant->tick_ns(), std::span<const double>(plant->position().data(), num_joints));
        in.plant_non_finite += robot.non_finite() - non_finite;
      } else if (type == markers_type) {
        if (!markers_codec.Deserialize(s.payload, *frame)) continue;
        ++in.marker_frames;
        const uint32_t n = std::min<uint32_t>(frame->num_markers(), msg::MAX_MARKERS);
        Eigen::Matrix3Xd y(3, n);
        for (uint32_t i = 0; i < n; ++i) {
          const auto& m = frame->markers()[i];
          for (int a = 0; a < 3; ++a) {
            y(a, i) = m.visible() ? record_fidelity_detail::Missing(m.p_world()[a]) : std::nan("");
          }
        }
        markers[frame->stamps().capture_ns()] = std::move(y);
      } else if (type == model_type) {
        if (!model_codec.Deserialize(s.payload, *model)) continue;
        if (in.model_yaml.empty()) in.model_yaml = std::string(model->model_yaml().c_str());
        if (in.marker_names.empty()) {
          for (uint32_t i = 0; i < std::min<uint32_t>(model->num_markers(), msg::MAX_MARKERS); ++i) {
            in.marker_names.emplace_back(model->markers()[i].name().c_str());
          }
        }
      }
    } catch (const std::out_of_range&) {
      continue;  // a record body shorter than its kind needs
    }
  }
  in.ignored_bytes = reader.ignored_bytes();
  in.performer = performer.Build();
  in.robot = robot.Build();
  if (playback.playback != nullptr) in.played = played.Build();
  if (in.performer.size() < 2) {
    throw FidelityError(path + ": " + std::to_string(in.performer.size()) +
                        " usable body poses (mimic/body_pose): record the ik's output (mimic-record --topics all)");
  }
  if (in.robot.size() < 2) {
    throw FidelityError(path + ": " + std::to_string(in.robot.size()) + " plant states (mimic/plant_state) after the " +
                        "lead-in (" + std::to_string(in.plant_lead_in) + " before the first tracking command)");
  }
  for (auto& [t, f] : pose_frames) {
    const auto m = markers.find(t);
    if (m == markers.end()) continue;
    f.y_world = std::move(m->second);
    in.frames.push_back(std::move(f));
  }
  return in;
}

/// The performer model of a recording: the file `model_path` when given, else the YAML the recording
/// carries (mimic/model). nullopt when neither is there. Throws PerformerModelError for a bad model.
inline std::optional<PerformerModel> FidelityModel(const RecordedFidelityInput& in, const std::string& model_path) {
  if (!model_path.empty()) return LoadPerformerModel(model_path);
  if (in.model_yaml.empty()) return std::nullopt;
  // LoadPerformerModel reads a file: the YAML goes through a private temporary one
  std::string tmp = (std::filesystem::temp_directory_path() / "mimic-model-XXXXXX.yaml").string();
  const int fd = ::mkstemps(tmp.data(), 5);
  if (fd < 0) throw PerformerModelError(tmp + ": cannot create a temporary file for the recording's model");
  ::close(fd);
  {
    std::ofstream out(tmp, std::ios::binary);
    out << in.model_yaml;
  }
  try {
    PerformerModel m = LoadPerformerModel(tmp);
    std::filesystem::remove(tmp);
    return m;
  } catch (const PerformerModelError& e) {
    std::filesystem::remove(tmp);
    throw PerformerModelError(std::string("the recording's model (mimic/model): ") + e.what());
  }
}

/// Every fidelity figure of a recording.
struct RecordedFidelity {
  FidelityReport joints;
  SampleErrors errors_zero, errors_best;        ///< per compared robot sample, RMS over the joints
  std::optional<MarkerErrorFigures> markers_zero, markers_best;  ///< when frames and a model are there
  std::string markers_missing;  ///< why there is no marker error ("" when there is)
};

inline RecordedFidelity AnalyseFidelity(const KinematicModel& db, const RecordedFidelityInput& in,
                                        const std::optional<PerformerModel>& model, const FidelityOptions& options) {
  RecordedFidelity f;
  const std::vector<int> joints = MocapJoints(db);
  f.joints = CompareJointSeries(db, in.performer, in.robot, joints, options);
  f.errors_zero = SampleErrorsAtLag(in.performer, in.robot, joints, options, 0.0);
  f.errors_best = SampleErrorsAtLag(in.performer, in.robot, joints, options, f.joints.at_best.lag);
  if (!model) {
    f.markers_missing = "no performer model (mimic/model in the recording, or --model)";
  } else if (in.frames.empty()) {
    f.markers_missing = "no marker frames (mimic/markers) matching the body poses in the recording";
  } else {
    // the model marker of each column of the frames: by the names mimic/model gives them, else in order
    const int columns = static_cast<int>(in.frames.front().y_world.cols());
    std::vector<int> marker_of(columns, -1);
    int matched = 0;
    for (int c = 0; c < columns; ++c) {
      if (!in.marker_names.empty()) {
        if (static_cast<size_t>(c) < in.marker_names.size()) marker_of[c] = model->MarkerIndex(in.marker_names[c]);
      } else if (c < static_cast<int>(model->markers.size())) {
        marker_of[c] = c;
      }
      matched += marker_of[c] >= 0;
    }
    if (matched == 0 || (in.marker_names.empty() && static_cast<size_t>(columns) != model->markers.size())) {
      f.markers_missing = "the marker frames' " + std::to_string(columns) + " markers are not the model's " +
                          std::to_string(model->markers.size());
      return f;
    }
    // only the frames of the robot's comparison span: the same take the joint figures describe
    std::vector<PoseFrame> frames;
    for (const PoseFrame& p : in.frames) {
      if (p.capture_ns < f.joints.first_ns - static_cast<int64_t>(options.lag_max * 1e9) ||
          p.capture_ns > f.joints.last_ns || p.y_world.cols() != columns) {
        continue;
      }
      PoseFrame q = p;
      q.y_world.setConstant(3, static_cast<Eigen::Index>(model->markers.size()), std::nan(""));
      for (int c = 0; c < columns; ++c) {
        if (marker_of[c] >= 0) q.y_world.col(marker_of[c]) = p.y_world.col(c);
      }
      frames.push_back(std::move(q));
    }
    f.markers_zero = PostureMarkerErrors(*model, frames, in.robot, 0.0);
    f.markers_best = PostureMarkerErrors(*model, frames, in.robot, f.joints.at_best.lag);
  }
  return f;
}

/// The lines a person reads: the joint figures (FidelityText) and the marker error.
inline std::vector<std::string> RecordedFidelityText(const RecordedFidelity& f) {
  std::vector<std::string> lines = FidelityText(f.joints);
  char buf[512];
  if (f.markers_zero && f.markers_zero->frames > 0) {
    std::snprintf(buf, sizeof(buf),
                  "marker error of the robot's posture (per-frame median over the markers seen), %d frames: "
                  "lag 0 median %.1f mm (p95 %.1f, max %.1f); at the best lag median %.1f mm; the ik's own "
                  "residual median %.2f mm",
                  f.markers_zero->frames, f.markers_zero->median * 1e3, f.markers_zero->p95 * 1e3,
                  f.markers_zero->max * 1e3, f.markers_best->median * 1e3, f.markers_zero->ik_median * 1e3);
    lines.push_back(buf);
  } else {
    lines.push_back("marker error: not computed: " +
                    (f.markers_missing.empty() ? std::string("no frame inside the robot's series") : f.markers_missing));
  }
  return lines;
}

/// The one-line summary scripts read (tests/bench/fidelity.sh): degrees, ms, mm; "nan" when absent.
inline std::string FidelityMachineLine(const RecordedFidelity& f) {
  constexpr double kDeg = 180.0 / M_PI;
  const double m0 = f.markers_zero && f.markers_zero->frames ? f.markers_zero->median * 1e3 : std::nan("");
  const double mb = f.markers_best && f.markers_best->frames ? f.markers_best->median * 1e3 : std::nan("");
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "fidelity: rms0 %.3f deg, max0 %.2f deg, lag %.1f ms, rms_best %.3f deg, max_best %.2f deg, "
                "marker_median0 %.2f mm, marker_median_best %.2f mm, compared %lld",
                f.joints.at_zero.overall.rms * kDeg, f.joints.at_zero.overall.max * kDeg, f.joints.at_best.lag * 1e3,
                f.joints.at_best.overall.rms * kDeg, f.joints.at_best.overall.max * kDeg, m0, mb,
                static_cast<long long>(f.joints.compared));
  return buf;
}

/// Writes the performer's series as a joint trajectory CSV in mimic-convert's format
/// (`frame,time,rx,ry,rz,dx,dy,dz,<joints>`, rad, m): resampled on a uniform grid at the median
/// interval of its poses (linearly; the root pose from the nearest pose), over [first_ns, last_ns].
/// Throws std::runtime_error naming the file.
inline void WritePerformerJointsCsv(const KinematicModel& db, const RecordedFidelityInput& in, int64_t first_ns,
                                    int64_t last_ns, const std::string& path) {
  const JointSeries& p = in.performer;
  std::vector<int64_t> dt;
  for (int k = 0; k + 1 < p.size(); ++k) dt.push_back(p.t_ns[k + 1] - p.t_ns[k]);
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const int64_t h = dt[dt.size() / 2];
  first_ns = std::max(first_ns, p.t_ns.front());
  last_ns = std::min(last_ns, p.t_ns.back());
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error(path + ": cannot write");
    out << "frame,time,rx,ry,rz,dx,dy,dz";
    for (const Joint& j : db.joints()) out << ',' << j.name;
    out << '\n';
    SeriesCursor cursor(p);
    Eigen::VectorXd q(p.num_joints());
    char buf[48];
    int frame = 0;
    for (int64_t t = first_ns; t <= last_ns; t += h, ++frame) {
      cursor.At(t, q);
      auto root = in.roots.lower_bound(t);
      if (root == in.roots.end()) --root;
      out << frame;
      std::snprintf(buf, sizeof(buf), ",%.6f", static_cast<double>(t - first_ns) * 1e-9);
      out << buf;
      for (int a = 0; a < 3; ++a) {
        std::snprintf(buf, sizeof(buf), ",%.9g", root->second.r[a]);
        out << buf;
      }
      for (int a = 0; a < 3; ++a) {
        std::snprintf(buf, sizeof(buf), ",%.9g", root->second.p[a]);
        out << buf;
      }
      for (int j = 0; j < q.size(); ++j) {
        std::snprintf(buf, sizeof(buf), ",%.9g", q[j]);
        out << buf;
      }
      out << '\n';
    }
    if (!out.flush()) throw std::runtime_error(path + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace mimic::tools
