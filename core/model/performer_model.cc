#include "core/model/performer_model.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>
#include <utility>

#include <tinyxml2.h>
#include <yaml-cpp/yaml.h>

namespace mimic {

const char* ChainConvergenceName(ChainConvergence c) {
  switch (c) {
    case ChainConvergence::kConverged: return "converged";
    case ChainConvergence::kRestarted: return "restarted";
    case ChainConvergence::kNotConverged: return "not converged";
  }
  return "converged";
}
namespace {

constexpr double kMm = 1000.0;          // metres -> millimetres at the file boundary
constexpr double kDeg = 180.0 / M_PI;   // radians -> degrees at the file boundary
constexpr int kFormatVersion = 1;
constexpr const char* kAxisNames[] = {"x", "y", "z"};

YAML::Node Vec(const Eigen::Vector3d& v, double scale) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < 3; ++i) n.push_back(std::round(v[i] * scale * 1e6) / 1e6);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

YAML::Node Pair(double a, double b) {
  YAML::Node n(YAML::NodeType::Sequence);
  n.push_back(std::round(a * 1e6) / 1e6);
  n.push_back(std::round(b * 1e6) / 1e6);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

// Reading with messages that name the file and the field.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw PerformerModelError(path_ + ": " + field + ": " + problem);
  }
  YAML::Node Need(const YAML::Node& parent, const std::string& key, const std::string& field) const {
    if (!parent.IsMap() || !parent[key]) Fail(field + "." + key, "missing");
    return parent[key];
  }
  /// `parent[key]` of a map (an undefined node when absent); fails when `parent` is not a map.
  YAML::Node Child(const YAML::Node& parent, const std::string& key, const std::string& field) const {
    if (!parent.IsMap()) Fail(field, "expected a map");
    return parent[key];
  }
  /// The name a map key gives (a part, marker, joint or chain); fails for a key that is a list or map.
  std::string Key(const YAML::Node& key, const std::string& field) const {
    if (!key.IsScalar()) Fail(field, "a key that is a list or map, not a name");
    return key.Scalar();
  }
  double Number(const YAML::Node& n, const std::string& field) const {
    double v;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(field, "not a number");
    }
    if (!std::isfinite(v)) Fail(field, "not finite");
    return v;
  }
  Eigen::Vector3d Vec3(const YAML::Node& n, const std::string& field, double scale) const {
    if (!n.IsSequence() || n.size() != 3) Fail(field, "expected [x, y, z]");
    return Eigen::Vector3d(Number(n[0], field + "[0]"), Number(n[1], field + "[1]"),
                           Number(n[2], field + "[2]")) /
           scale;
  }
  std::string Str(const YAML::Node& n, const std::string& field) const {
    try {
      return n.as<std::string>();
    } catch (const YAML::Exception&) {
      Fail(field, "not a string");
    }
  }
  int Int(const YAML::Node& n, const std::string& field) const {
    try {
      return n.as<int>();
    } catch (const YAML::Exception&) {
      Fail(field, "not an integer");
    }
  }
  /// [first, last] frame numbers.
  std::pair<int, int> Frames(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence() || n.size() != 2) Fail(field, "expected [first, last]");
    return {Int(n[0], field + "[0]"), Int(n[1], field + "[1]")};
  }

 private:
  std::string path_;
};

YAML::Node PoseNode(const Eigen::Isometry3d& X) {
  YAML::Node n;
  n["position"] = Vec(X.translation(), kMm);
  n["rotation_vector"] = Vec(VectorFromRotation(X.linear()), kDeg);
  return n;
}

Eigen::Isometry3d ReadPose(const Reader& rd, const YAML::Node& n, const std::string& field) {
  const Eigen::Vector3d p = rd.Vec3(rd.Need(n, "position", field), field + ".position", kMm);
  const Eigen::Vector3d r = rd.Vec3(rd.Need(n, "rotation_vector", field), field + ".rotation_vector", kDeg);
  // SavePerformerModel writes angles up to 180 deg; beyond a turn a file is wrong, and a huge finite
  // one would overflow |r|^2 in RotationFromVector into a NaN rotation
  if (!(r.norm() <= 2.0 * M_PI)) rd.Fail(field + ".rotation_vector", "more than one turn (360 deg)");
  return PoseFromVectors(r, p);
}

}  // namespace

std::vector<BodyPoint> PerformerModel::BodyPoints() const {
  std::vector<BodyPoint> out;
  out.reserve(markers.size());
  for (const ModelMarker& m : markers) {
    out.push_back({kinematics.PartLink(m.part), kinematics.G(m.part) * m.y_part});
  }
  return out;
}

int PerformerModel::MarkerIndex(const std::string& marker_name) const {
  for (size_t i = 0; i < markers.size(); ++i) {
    if (markers[i].name == marker_name) return static_cast<int>(i);
  }
  return -1;
}

void SavePerformerModel(const PerformerModel& model, const std::string& path) {
  YAML::Node root;
  root["mimic_performer_model"] = kFormatVersion;
  root["name"] = model.name;
  root["units"]["length"] = "mm";
  root["units"]["angle"] = "deg";
  root["frames"] = "All positions and axes are in the global body frame B at zero configuration "
                   "(x forward, y left, z up; origin midway between the shoulder markers). "
                   "Part frames G_x have their origin at the centroid of the part's markers (Eq. 7).";

  YAML::Node src;
  src["zero"]["file"] = model.source.zero_file;
  src["zero"]["frames"] = Pair(model.source.zero_first, model.source.zero_last);
  src["reference_pose"] = model.source.reference_pose;
  if (!model.source.rom_file.empty()) {
    src["rom"]["file"] = model.source.rom_file;
    src["rom"]["frames"] = Pair(model.source.rom_first, model.source.rom_last);
  }
  if (!model.source.reused_model.empty()) src["reused_model"] = model.source.reused_model;
  src["markerset"] = model.source.markerset;
  root["source"] = src;
  root["body_frame_in_zero_trial"] = PoseNode(model.X_world_B_zero);

  // Parts: G_x and the local marker coordinates y_j.
  YAML::Node parts;
  for (BodyPart p : AllBodyParts()) {
    YAML::Node part;
    part["G"] = PoseNode(model.kinematics.G(p));
    YAML::Node markers(YAML::NodeType::Map);
    for (const ModelMarker& m : model.markers) {
      if (m.part == p) markers[m.name] = Vec(m.y_part, kMm);
    }
    part["markers"] = markers;
    parts[std::string(BodyPartName(p))] = part;
  }
  root["parts"] = parts;

  // Joints: the axis (parallel to a body axis), its two free location coordinates (Eq. 8, as in
  // the paper's Table 1), the limits in force.
  YAML::Node joints;
  for (const Joint& j : model.kinematics.joints()) {
    YAML::Node jn;
    const std::array<int, 2> free = j.free_axes();
    jn["axis"] = std::string(j.n_B[j.body_axis] > 0 ? "+" : "-") + kAxisNames[j.body_axis];
    YAML::Node loc;
    loc[kAxisNames[free[0]]] = std::round(j.q_B[free[0]] * kMm * 1e4) / 1e4;
    loc[kAxisNames[free[1]]] = std::round(j.q_B[free[1]] * kMm * 1e4) / 1e4;
    loc.SetStyle(YAML::EmitterStyle::Flow);
    jn["location"] = loc;
    jn["human_limits"] = Pair(j.human_lower * kDeg, j.human_upper * kDeg);
    jn["db_limits"] = Pair(j.lower * kDeg, j.upper * kDeg);
    jn["mocap"] = j.mocap;
    joints[j.name] = jn;
  }
  root["joints"] = joints;

  YAML::Node chains(YAML::NodeType::Map);
  for (const auto& [name, c] : model.chains) {
    YAML::Node cn;
    cn["frames_used"] = c.frames_used;
    cn["frames_skipped"] = c.frames_skipped;
    cn["rms_residual_mm"] = std::round(c.rms_residual * kMm * 1e4) / 1e4;
    cn["iterations"] = c.iterations;
    cn["termination"] = c.termination;
    cn["convergence"] = ChainConvergenceName(c.convergence);
    cn["noise_rms_mm"] = std::round(c.noise_rms * kMm * 1e4) / 1e4;
    cn["restarts"] = c.restarts;
    chains[name] = cn;
  }
  root["chains"] = chains;
  root["solver_report"] = model.solver_report;

  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << root;
  if (!out.good()) throw PerformerModelError(path + ": cannot write the model: " + out.GetLastError());

  // atomic write: a temporary beside the target, then rename
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw PerformerModelError(path + ": cannot create " + tmp);
    f << "# mimic performer model (DB structure at the performer's dimensions)\n" << out.c_str() << "\n";
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      throw PerformerModelError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw PerformerModelError(path + ": cannot rename " + tmp + " to it");
  }
}

PerformerModel LoadPerformerModel(const std::string& path) {
  return LoadPerformerModel(path, KinematicModel::Db());
}

PerformerModel LoadPerformerModel(const std::string& path, const KinematicModel& db) {
  if (!std::filesystem::exists(path)) throw PerformerModelError(path + ": no such file");
  YAML::Node loaded;
  try {
    loaded = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw PerformerModelError(path + ": not a readable YAML file: " + e.what());
  }
  // read through const nodes: yaml-cpp's non-const operator[] turns a node into a map; const and
  // non-const alike throw YAML::BadSubscript on a scalar, so every subscript below is of a map
  const YAML::Node& root = loaded;
  const Reader rd(path);
  if (!root.IsMap() || !root["mimic_performer_model"]) {
    rd.Fail("mimic_performer_model", "missing: not a mimic performer model");
  }
  if (rd.Int(root["mimic_performer_model"], "mimic_performer_model") != kFormatVersion) {
    rd.Fail("mimic_performer_model", "unsupported format version");
  }
  const YAML::Node units = rd.Need(root, "units", "");
  if (rd.Str(rd.Need(units, "length", "units"), "units.length") != "mm") rd.Fail("units.length", "must be mm");
  if (rd.Str(rd.Need(units, "angle", "units"), "units.angle") != "deg") rd.Fail("units.angle", "must be deg");

  PerformerModel model;
  model.name = root["name"] ? rd.Str(root["name"], "name") : "";
  model.kinematics = db;
  if (const YAML::Node src = root["source"]) {
    if (const YAML::Node zero = rd.Child(src, "zero", "source")) {
      model.source.zero_file = rd.Str(rd.Need(zero, "file", "source.zero"), "source.zero.file");
      std::tie(model.source.zero_first, model.source.zero_last) =
          rd.Frames(rd.Need(zero, "frames", "source.zero"), "source.zero.frames");
    }
    if (const YAML::Node rom = src["rom"]) {
      model.source.rom_file = rd.Str(rd.Need(rom, "file", "source.rom"), "source.rom.file");
      std::tie(model.source.rom_first, model.source.rom_last) =
          rd.Frames(rd.Need(rom, "frames", "source.rom"), "source.rom.frames");
    }
    if (src["reference_pose"]) model.source.reference_pose = rd.Str(src["reference_pose"], "source.reference_pose");
    if (src["reused_model"]) model.source.reused_model = rd.Str(src["reused_model"], "source.reused_model");
    if (src["markerset"]) model.source.markerset = rd.Str(src["markerset"], "source.markerset");
  }
  if (root["body_frame_in_zero_trial"]) {
    model.X_world_B_zero = ReadPose(rd, root["body_frame_in_zero_trial"], "body_frame_in_zero_trial");
  }

  // parts: every one of the 15, no unknown ones; marker names unique
  const YAML::Node parts = rd.Need(root, "parts", "");
  if (!parts.IsMap()) rd.Fail("parts", "expected a map of body parts");
  for (const auto& kv : parts) {
    const std::string name = rd.Key(kv.first, "parts");
    if (!BodyPartFromName(name)) rd.Fail("parts." + name, "unknown body part");
  }
  std::set<std::string> marker_names;
  for (BodyPart p : AllBodyParts()) {
    const std::string pname(BodyPartName(p));
    const YAML::Node part = rd.Need(parts, pname, "parts");
    model.kinematics.SetPartFrame(p, ReadPose(rd, rd.Need(part, "G", "parts." + pname), "parts." + pname + ".G"));
    const YAML::Node markers = part["markers"];
    if (!markers) continue;
    if (!markers.IsMap()) rd.Fail("parts." + pname + ".markers", "expected a map name: [x, y, z]");
    for (const auto& m : markers) {
      const std::string mname = rd.Key(m.first, "parts." + pname + ".markers");
      const std::string field = "parts." + pname + ".markers." + mname;
      if (!marker_names.insert(mname).second) rd.Fail(field, "marker named twice");
      model.markers.push_back({mname, p, rd.Vec3(m.second, field, kMm)});
    }
  }
  if (model.markers.empty()) rd.Fail("parts", "no markers");

  // joints: every joint of the structure, no unknown ones, axis as in DB
  const YAML::Node joints = rd.Need(root, "joints", "");
  if (!joints.IsMap()) rd.Fail("joints", "expected a map of joints");
  for (const auto& kv : joints) {
    const std::string name = rd.Key(kv.first, "joints");
    if (db.JointIndex(name) < 0) rd.Fail("joints." + name, "not a joint of DB");
  }
  for (int j = 0; j < db.num_joints(); ++j) {
    const Joint& jt = db.joint(j);
    const std::string field = "joints." + jt.name;
    const YAML::Node jn = rd.Need(joints, jt.name, "joints");
    const std::string axis = rd.Str(rd.Need(jn, "axis", field), field + ".axis");
    const std::string expected = std::string(jt.n_B[jt.body_axis] > 0 ? "+" : "-") + kAxisNames[jt.body_axis];
    if (axis != expected) rd.Fail(field + ".axis", "is " + axis + ", DB's structure has " + expected);
    const YAML::Node loc = rd.Need(jn, "location", field);
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    for (int a : jt.free_axes()) {
      q[a] = rd.Number(rd.Need(loc, kAxisNames[a], field + ".location"), field + ".location." + kAxisNames[a]) / kMm;
    }
    model.kinematics.SetAxisPoint(j, q);
    const YAML::Node hl = rd.Need(jn, "human_limits", field);
    if (!hl.IsSequence() || hl.size() != 2) rd.Fail(field + ".human_limits", "expected [lower, upper]");
    const double lo = rd.Number(hl[0], field + ".human_limits[0]") / kDeg;
    const double hi = rd.Number(hl[1], field + ".human_limits[1]") / kDeg;
    if (!(lo < hi)) rd.Fail(field + ".human_limits", "lower limit is not below upper limit");
    model.kinematics.SetHumanLimits(j, lo, hi);
  }

  if (const YAML::Node chains = root["chains"]; chains && chains.IsMap()) {
    for (const auto& kv : chains) {
      const std::string name = rd.Key(kv.first, "chains");
      const std::string field = "chains." + name;
      if (!kv.second.IsMap()) rd.Fail(field, "expected a map");
      ChainReport c;
      if (kv.second["frames_used"]) c.frames_used = rd.Int(kv.second["frames_used"], field + ".frames_used");
      if (kv.second["frames_skipped"]) c.frames_skipped = rd.Int(kv.second["frames_skipped"], field + ".frames_skipped");
      if (kv.second["rms_residual_mm"]) c.rms_residual = rd.Number(kv.second["rms_residual_mm"], field + ".rms_residual_mm") / kMm;
      if (kv.second["iterations"]) c.iterations = rd.Int(kv.second["iterations"], field + ".iterations");
      if (kv.second["termination"]) c.termination = rd.Str(kv.second["termination"], field + ".termination");
      if (kv.second["convergence"]) {
        const std::string v = rd.Str(kv.second["convergence"], field + ".convergence");
        bool known = false;
        for (ChainConvergence cc : {ChainConvergence::kConverged, ChainConvergence::kRestarted, ChainConvergence::kNotConverged}) {
          if (v == ChainConvergenceName(cc)) {
            c.convergence = cc;
            known = true;
          }
        }
        if (!known) rd.Fail(field + ".convergence", "'" + v + "' is not converged, restarted or not converged");
      }
      if (kv.second["noise_rms_mm"]) c.noise_rms = rd.Number(kv.second["noise_rms_mm"], field + ".noise_rms_mm") / kMm;
      if (kv.second["restarts"]) c.restarts = rd.Int(kv.second["restarts"], field + ".restarts");
      model.chains[name] = c;
    }
  }
  if (root["solver_report"]) model.solver_report = rd.Str(root["solver_report"], "solver_report");
  return model;
}

void WritePerformerUrdf(const PerformerModel& model, const std::string& db_urdf_path, const std::string& path) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(db_urdf_path.c_str()) != tinyxml2::XML_SUCCESS) {
    throw PerformerModelError(db_urdf_path + ": cannot read DB's URDF");
  }
  const KinematicModel& k = model.kinematics;
  // A link that is the URDF child of joint j lies on j's axis; along the axis, place it at the
  // coordinate of the nearest body-part frame at or below it (a marker centroid, Eq. 7).
  std::map<std::string, Eigen::Vector3d> urdf_child_origin;
  for (int l = 1; l < k.num_links(); ++l) {
    const Link& link = k.link(l);
    if (link.joint < 0) continue;
    const Joint& j = k.joint(link.joint);
    const int child = link.joint_sign > 0 ? l : link.parent;
    // the nearest body part at or below `child` in the torso tree (or the torso itself)
    int part_link = child;
    while (!k.link(part_link).part) {
      int next = -1;
      for (int c = 0; c < k.num_links(); ++c) {
        if (k.link(c).parent == part_link) {
          next = c;
          break;
        }
      }
      if (next < 0) break;
      part_link = next;
    }
    Eigen::Vector3d o = j.q_B;
    o[j.body_axis] = k.link(part_link).X_B_link0.translation()[j.body_axis];
    urdf_child_origin[k.link(child).name] = o;
  }
  urdf_child_origin["pelvis"] = k.G(BodyPart::kPelvis).translation();
  tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  robot->SetAttribute("name", ("db_scaled_" + model.name).c_str());
  for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* parent = j->FirstChildElement("parent")->Attribute("link");
    const char* child = j->FirstChildElement("child")->Attribute("link");
    if (!urdf_child_origin.count(parent) || !urdf_child_origin.count(child)) continue;
    const Eigen::Vector3d offset = urdf_child_origin[child] - urdf_child_origin[parent];
    char xyz[128];
    std::snprintf(xyz, sizeof(xyz), "%.6f %.6f %.6f", offset.x(), offset.y(), offset.z());
    j->FirstChildElement("origin")->SetAttribute("xyz", xyz);
  }
  const std::string tmp = path + ".tmp";
  if (doc.SaveFile(tmp.c_str()) != tinyxml2::XML_SUCCESS) {
    std::remove(tmp.c_str());
    throw PerformerModelError(path + ": cannot write the scaled URDF");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw PerformerModelError(path + ": cannot rename " + tmp + " to it");
  }
}

}  // namespace mimic
