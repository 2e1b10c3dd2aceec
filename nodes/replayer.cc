#include "nodes/replayer.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/capture/capture_file.h"

namespace mimic::nodes {
namespace {

constexpr int kMaxMarkers = 128;  // MarkerFrame.markers capacity (idl/stamps.idl MAX_MARKERS)

void Require(bool ok, const std::string& field, const std::string& problem) {
  if (!ok) throw std::invalid_argument("--" + field + ": " + problem);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

void ReplayerConfig::Validate() const {
  Require(!trial.empty(), "trial", "a trial file is required");
  Require(!model.empty(), "model", "a performer model file is required");
  Require(system == "certus" || system == "3020", "system", "must be certus or 3020, got '" + system + "'");
  Require(std::isfinite(marker_frequency) && marker_frequency >= 0, "marker-frequency", "must be >= 0");
  Require(std::isfinite(rate) && rate >= 0, "rate", "must be >= 0");
  Require(std::isfinite(speed) && speed > 0 && speed <= 100, "speed", "must be in (0, 100]");
  Require(std::isfinite(start) && start >= 0, "start", "must be >= 0");
  Require(std::isfinite(seconds) && seconds >= 0, "seconds", "must be >= 0");
  Require(std::isfinite(noise_mm) && noise_mm >= 0, "noise-mm", "must be >= 0");
  Require(occlusion >= 0 && occlusion < 0.5, "occlusion", "must be in [0, 0.5)");
  Require(burst_frames >= 1, "burst-frames", "must be >= 1");
  Require(std::isfinite(latency_ms) && latency_ms >= 0, "latency-ms", "must be >= 0");
}

ReplayerCore::ReplayerCore(const ReplayerConfig& config) : config_(config) {
  config_.Validate();
  model_ = LoadPerformerModel(config_.model);
  model_yaml_ = ReadText(config_.model);
  TrcOptions trc;
  trc.y_up_to_z_up = config_.trc_y_up;
  const MarkerTrial trial = ReadCaptureFile(config_.trial, trc);

  // the model's markers, in model order, are the replayed columns (strobe order)
  if (static_cast<int>(model_.markers.size()) > kMaxMarkers) {
    throw std::runtime_error(config_.model + ": " + std::to_string(model_.markers.size()) + " markers, more than the " +
                             std::to_string(kMaxMarkers) + " a MarkerFrame holds");
  }
  OptotrakSamplerConfig sc;
  sc.system = config_.system == "3020" ? OptotrakSystem::k3020 : OptotrakSystem::kCertus;
  sc.marker_frequency = config_.marker_frequency;
  sc.frame_rate = config_.rate;
  sc.start_time = config_.start;
  sc.loop = config_.loop;
  sc.noise_sigma = config_.noise_mm * 1e-3;
  sc.occlusion.fraction = config_.occlusion;
  sc.occlusion.mean_burst = config_.burst_frames;
  sc.seed = static_cast<uint64_t>(config_.seed);
  std::string missing;
  for (const ModelMarker& m : model_.markers) {
    const int c = trial.MarkerIndexByName(m.name);
    if (c < 0) missing += (missing.empty() ? "" : ", ") + m.name;
    sc.columns.push_back(c);
    matched_labels_.push_back(c < 0 ? "" : trial.labels[c]);
  }
  if (!missing.empty()) {
    throw std::runtime_error(config_.trial + ": lacks the model's markers " + missing + " (model " + config_.model + ")");
  }
  try {
    sampler_ = std::make_unique<OptotrakSampler>(trial, sc);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(config_.trial + ": " + e.what());
  }
  frame_ = sampler_->MakeFrame();
  const OptotrakTiming& t = sampler_->timing();
  period_ns_ = static_cast<int64_t>(std::llround(1e9 / (t.frame_rate * config_.speed)));
  strobe_offset_ns_.resize(t.num_markers);
  for (int i = 0; i < t.num_markers; ++i) {
    strobe_offset_ns_[i] =
        static_cast<int64_t>(std::llround(1e9 * (t.StrobeOffset(i) - t.StrobeOffset(t.num_markers - 1)) / config_.speed));
  }
}

int64_t ReplayerCore::CaptureOffsetNs(int64_t k) const {
  // frame k's last strobe, in wall time from the start instant
  const OptotrakTiming& t = sampler_->timing();
  return static_cast<int64_t>(std::llround(1e9 * (t.FrameTime(k) + t.StrobeOffset(t.num_markers - 1)) / config_.speed));
}

bool ReplayerCore::Fill(int64_t k, int64_t start_ns, mimic_msgs::msg::MarkerFrame& out) {
  const int64_t per_pass = sampler_->num_frames();
  if (!config_.loop && k >= per_pass) return false;
  sampler_->Sample(k, frame_);
  out.seq(static_cast<uint64_t>(k));
  out.frame(static_cast<uint64_t>(per_pass > 0 ? k % per_pass : k));
  out.loop(static_cast<uint32_t>(per_pass > 0 ? k / per_pass : 0));
  out.model_seq(0);
  out.rate_hz(sampler_->timing().frame_rate * config_.speed);
  out.stamps().capture_ns(start_ns + CaptureOffsetNs(k));
  out.stamps().publish_ns(0);
  const int n = sampler_->num_markers();
  out.num_markers(static_cast<uint32_t>(n));
  auto& markers = out.markers();
  for (int i = 0; i < n; ++i) {
    const auto p = frame_.positions.col(i);
    const bool seen = p.allFinite();
    for (int a = 0; a < 3; ++a) markers[i].p_world()[a] = seen ? p[a] : mimic_msgs::msg::BAD_FLOAT;
    markers[i].visible(seen);
    markers[i].strobe_offset_ns(strobe_offset_ns_[i]);
  }
  return true;
}

void ReplayerCore::FillModel(uint64_t seq, int64_t stamp_ns, mimic_msgs::msg::PerformerModel& out) const {
  out.seq(seq);
  out.stamp_ns(stamp_ns);
  out.name(model_.name.substr(0, 255));
  out.source(config_.model.substr(0, 1023));
  out.rate_hz(sampler_->timing().frame_rate * config_.speed);
  out.num_markers(static_cast<uint32_t>(model_.markers.size()));
  for (size_t i = 0; i < model_.markers.size(); ++i) {
    out.markers()[i].name(model_.markers[i].name.substr(0, 63));
    out.markers()[i].part(static_cast<int16_t>(model_.markers[i].part));
  }
  out.model_yaml(model_yaml_.size() <= 262143 ? model_yaml_ : std::string());
}

}  // namespace mimic::nodes
