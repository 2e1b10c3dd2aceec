#include "sim/planning/joint_clip.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace mimic {
namespace {

constexpr int kRootColumns = 8;  // frame, time, rx, ry, rz, dx, dy, dz
constexpr double kTimeResolution = 1e-6;  // s: the time column's 6 decimals

std::vector<std::string> ExpectedHeader(const KinematicModel& model) {
  std::vector<std::string> h = {"frame", "time", "rx", "ry", "rz", "dx", "dy", "dz"};
  for (const Joint& j : model.joints()) h.push_back(j.name);
  return h;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  size_t begin = 0;
  for (;;) {
    const size_t comma = line.find(',', begin);
    fields.push_back(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return fields;
}

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

}  // namespace

double JointClip::rate_hz() const {
  if (time.size() < 2) return 0.0;
  // the median interval; when every interval is within 1 % of it, the mean over the whole clip
  std::vector<double> dt;
  for (size_t i = 1; i < time.size(); ++i) dt.push_back(time[i] - time[i - 1]);
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  const bool uniform =
      std::all_of(dt.begin(), dt.end(), [&](double x) { return std::abs(x - median) <= 0.01 * median; });
  const double span = uniform ? duration() : median;
  const double rate = uniform ? (time.size() - 1) / span : 1.0 / median;
  // times carry 6 decimals: the rate is known to a relative kTimeResolution / span; a whole
  // number of Hz within that is the rate (120 Hz, not 120.00004 Hz)
  const double whole = std::round(rate);
  return std::abs(rate - whole) <= rate * kTimeResolution / span ? whole : rate;
}

JointClip ReadJointClipCsv(const std::string& path, const KinematicModel& model) {
  std::ifstream in(path);
  if (!in) throw JointClipError(path + ": cannot open the file");
  const std::vector<std::string> expected = ExpectedHeader(model);
  const size_t columns = expected.size();

  // the header: the 38 columns of the format, in order
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!Trim(line).empty()) break;
  }
  if (Trim(line).empty()) throw JointClipError(path + ": empty file (no header line)");
  const std::vector<std::string> header = SplitCsv(Trim(line));
  for (size_t c = 0; c < columns; ++c) {
    const std::string got = c < header.size() ? Trim(header[c]) : std::string("(nothing)");
    if (got != expected[c])
      throw JointClipError(path + ":" + std::to_string(line_no) + ": header column " + std::to_string(c + 1) +
                           " is '" + got + "', expected '" + expected[c] + "'");
  }

  // the frames
  JointClip clip;
  std::vector<double> v(columns);
  while (std::getline(in, line)) {
    ++line_no;
    const std::string text = Trim(line);
    if (text.empty()) continue;
    const std::vector<std::string> fields = SplitCsv(text);
    if (fields.size() < columns)
      throw JointClipError(path + ":" + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
                           " columns, expected at least " + std::to_string(columns));
    for (size_t c = 0; c < columns; ++c) {
      const std::string field = Trim(fields[c]);
      char* end = nullptr;
      errno = 0;
      v[c] = std::strtod(field.c_str(), &end);
      if (field.empty() || end != field.c_str() + field.size() || errno == ERANGE || !std::isfinite(v[c]))
        throw JointClipError(path + ":" + std::to_string(line_no) + ": column '" + expected[c] + "': '" + field +
                             "' is not a finite number");
    }
    if (v[0] != std::floor(v[0]))
      throw JointClipError(path + ":" + std::to_string(line_no) + ": column 'frame': not an integer");
    if (!clip.time.empty() && !(v[1] > clip.time.back()))
      throw JointClipError(path + ":" + std::to_string(line_no) + ": column 'time': " + fields[1] +
                           " does not increase on the previous frame");
    clip.frame.push_back(static_cast<std::int64_t>(v[0]));
    clip.time.push_back(v[1]);
    clip.r.emplace_back(v[2], v[3], v[4]);
    clip.d.emplace_back(v[5], v[6], v[7]);
    clip.theta.emplace_back(Eigen::Map<const Eigen::VectorXd>(v.data() + kRootColumns, model.num_joints()));
  }
  if (clip.time.empty()) throw JointClipError(path + ": no frames after the header");
  return clip;
}

void WriteJointClipCsv(const JointClip& clip, const KinematicModel& model, const std::string& path) {
  // the clip must be whole
  const size_t n = clip.time.size();
  if (clip.r.size() != n || clip.d.size() != n || clip.theta.size() != n)
    throw std::invalid_argument("WriteJointClipCsv: the clip's time, root and joint series differ in length");
  for (size_t f = 0; f < n; ++f)
    if (clip.theta[f].size() != model.num_joints())
      throw std::invalid_argument("WriteJointClipCsv: frame " + std::to_string(f + 1) + " has " +
                                  std::to_string(clip.theta[f].size()) + " joint angles, expected " +
                                  std::to_string(model.num_joints()));

  // write a temporary file beside the target, then rename it over the target
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  FILE* out = std::fopen(tmp.c_str(), "w");
  if (!out) throw JointClipError(path + ": cannot create " + tmp + ": " + std::strerror(errno));
  bool ok = true;
  const std::vector<std::string> header = ExpectedHeader(model);
  for (size_t c = 0; c < header.size(); ++c) ok = ok && std::fprintf(out, c ? ",%s" : "%s", header[c].c_str()) > 0;
  ok = ok && std::fputc('\n', out) != EOF;
  for (size_t f = 0; f < n && ok; ++f) {
    ok = std::fprintf(out, "%zu,%.6f", f + 1, clip.time[f]) > 0;
    for (int i = 0; i < 3 && ok; ++i) ok = std::fprintf(out, ",%.9g", clip.r[f][i]) > 0;
    for (int i = 0; i < 3 && ok; ++i) ok = std::fprintf(out, ",%.9g", clip.d[f][i]) > 0;
    for (int j = 0; j < model.num_joints() && ok; ++j) ok = std::fprintf(out, ",%.9g", clip.theta[f][j]) > 0;
    ok = ok && std::fputc('\n', out) != EOF;
  }
  ok = (std::fflush(out) == 0) && ok;
  ok = (std::fclose(out) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    throw JointClipError(path + ": writing " + tmp + " failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw JointClipError(path + ": cannot rename " + tmp + " to it: " + why);
  }
}

}  // namespace mimic
