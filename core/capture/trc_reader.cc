#include "core/capture/trc_reader.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace mimic {
namespace {

/// Lines of the header before the data: PathFileType, keys, values, labels, X1 Y1 Z1.
constexpr int kLabelLine = 4;

std::string_view Trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// Cells separated by tabs (blank cells kept, each trimmed).
std::vector<std::string_view> SplitTabs(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    cells.push_back(Trim(line.substr(start, tab == std::string_view::npos ? std::string_view::npos
                                                                          : tab - start)));
    if (tab == std::string_view::npos) break;
    start = tab + 1;
  }
  return cells;
}

/// Tokens separated by any run of tabs and blanks.
std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

/// The number in a whole cell, or nothing (blank, garbage, trailing characters).
std::optional<double> ParseNumber(std::string_view cell) {
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  if (cell.empty()) return std::nullopt;
  double value = 0.0;
  const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  if (error != std::errc() || end != cell.data() + cell.size()) return std::nullopt;
  return value;
}

/// The lines of `text` (without their line ends).
std::vector<std::string_view> Lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

std::string Number(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

}  // namespace

Eigen::Matrix3d YUpToZUpRotation() {
  Eigen::Matrix3d R;
  R << 1, 0, 0,
       0, 0, -1,
       0, 1, 0;
  return R;
}

Eigen::Matrix3d RotationToZUp(const std::string& axis) {
  Eigen::Matrix3d R;
  if (axis == "+z") {
    R.setIdentity();
  } else if (axis == "-z") {
    R << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // half turn about x
  } else if (axis == "+y") {
    R = YUpToZUpRotation();           // quarter turn about x: y -> z
  } else if (axis == "-y") {
    R << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // quarter turn about x: -y -> z
  } else if (axis == "+x") {
    R << 0, 0, -1, 0, 1, 0, 1, 0, 0;  // quarter turn about y: x -> z
  } else if (axis == "-x") {
    R << 0, 0, 1, 0, 1, 0, -1, 0, 0;  // quarter turn about y: -x -> z
  } else {
    throw std::invalid_argument("up axis '" + axis + "': expected +x, -x, +y, -y, +z or -z");
  }
  return R;
}

std::string UpAxis::Describe() const {
  char text[160];
  std::snprintf(text, sizeof(text), "%s (the upper markers %.2f m above the lower ones, %.1f deg from the axis, %d frames)",
                axis.c_str(), height, deviation_deg, frames);
  return text;
}

UpAxis DetectUpAxis(const MarkerTrial& trial, std::span<const int> upper, std::span<const int> lower) {
  constexpr double kMaxDeviationDeg = 30.0;
  constexpr double kMinHeight = 0.3;  // m
  // the mean of the per-frame difference of the centroids
  auto centroid = [&](int f, std::span<const int> columns, Eigen::Vector3d& c) {
    c.setZero();
    int n = 0;
    for (int col : columns) {
      if (col < 0 || col >= trial.num_markers() || !trial.visible(f, col)) continue;
      c += trial.frames[f].col(col);
      ++n;
    }
    if (n) c /= n;
    return n > 0;
  };
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), a, b;
  UpAxis up;
  for (int f = 0; f < trial.num_frames(); ++f) {
    if (centroid(f, upper, a) && centroid(f, lower, b)) {
      sum += a - b;
      ++up.frames;
    }
  }
  if (up.frames == 0) {
    throw CaptureFileError(trial.source + ": no frame has both head or shoulder and foot markers: cannot detect the up axis (give it)");
  }
  const Eigen::Vector3d d = sum / up.frames;
  int k = 0;
  d.cwiseAbs().maxCoeff(&k);
  up.axis = std::string(d[k] > 0 ? "+" : "-") + "xyz"[k];
  up.R_world_file = RotationToZUp(up.axis);
  up.height = std::abs(d[k]);
  up.deviation_deg = std::acos(std::min(1.0, std::abs(d[k]) / d.norm())) * 180.0 / M_PI;
  if (up.height < kMinHeight || up.deviation_deg > kMaxDeviationDeg) {
    throw CaptureFileError(trial.source + ": cannot detect the up axis: the head and shoulder markers are " +
                           Number(d.norm()) + " m from the foot markers, " + Number(up.deviation_deg) +
                           " deg from the nearest axis (" + up.axis + "); the performer is not upright or the labels are wrong (give the axis)");
  }
  return up;
}

void RotateTrial(MarkerTrial& trial, const Eigen::Matrix3d& R) {
  for (Eigen::Matrix3Xd& frame : trial.frames) frame = R * frame;  // NaN stays NaN
}

std::string OrientTrial(MarkerTrial& trial, const std::string& up, std::span<const int> upper, std::span<const int> lower) {
  std::string line = "up axis of " + trial.source + ": ";
  std::string axis = up;
  if (up == "auto") {
    const UpAxis detected = DetectUpAxis(trial, upper, lower);
    axis = detected.axis;
    line += "detected " + detected.Describe();
  } else {
    line += axis + " (given)";
  }
  const Eigen::Matrix3d R = RotationToZUp(axis);
  if (axis == "+z") return line + ", as mimic's world";
  RotateTrial(trial, R);
  return line + "; rotated into mimic's z-up world";
}

MarkerTrial ReadTrcText(std::string_view text, std::string source, const TrcOptions& options) {
  MarkerTrial trial;
  trial.source = source;
  trial.processor = "text";
  trial.storage = "text";
  const auto fail = [&](const std::string& where, const std::string& problem) {
    return CaptureFileError(source + ": " + where + ": " + problem);
  };
  auto& warnings = trial.warnings;

  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
  const std::vector<std::string_view> lines = Lines(text);

  // line 1: PathFileType
  if (lines.empty() || Lower(Trim(lines[0]).substr(0, 12)) != "pathfiletype") {
    throw fail("line 1", "does not start with PathFileType: not a TRC file");
  }
  if (lines.size() < kLabelLine) {
    throw fail("header", "the file has " + std::to_string(lines.size()) +
                             " lines; a TRC file needs at least 4 (PathFileType, keys, values, labels)");
  }

  // lines 2-3: header keys and their values
  const std::vector<std::string_view> keys = SplitWords(lines[1]);
  const std::vector<std::string_view> values = SplitWords(lines[2]);
  if (values.size() != keys.size()) {
    warnings.push_back("line 3 has " + std::to_string(values.size()) + " header values for " +
                       std::to_string(keys.size()) + " keys on line 2");
  }
  std::map<std::string, std::string> header;
  for (std::size_t i = 0; i < keys.size() && i < values.size(); ++i) {
    header.emplace(Lower(keys[i]), std::string(values[i]));
  }
  const auto header_number = [&](const char* key) -> std::optional<double> {
    const auto it = header.find(key);
    if (it == header.end()) return std::nullopt;
    return ParseNumber(it->second);
  };

  // rate
  const auto usable_rate = [](std::optional<double> r) { return r && std::isfinite(*r) && *r > 0; };
  const auto data_rate = header_number("datarate");
  const auto camera_rate = header_number("camerarate");
  if (usable_rate(data_rate)) {
    trial.rate_hz = *data_rate;
  } else if (usable_rate(camera_rate)) {
    trial.rate_hz = *camera_rate;
    warnings.push_back("DataRate is missing or not a positive number; used CameraRate (" +
                       Number(*camera_rate) + " Hz)");
  } else {
    throw fail("header", "no usable DataRate or CameraRate on lines 2-3");
  }

  // units
  double metres_per_unit = 1e-3;
  const auto units_it = header.find("units");
  trial.units_in_file = units_it == header.end() ? "" : units_it->second;
  const std::string unit = Lower(trial.units_in_file);
  if (unit.empty()) {
    warnings.push_back("Units is absent; assumed mm");
  } else if (unit == "mm") {
    metres_per_unit = 1e-3;
  } else if (unit == "cm") {
    metres_per_unit = 1e-2;
  } else if (unit == "m") {
    metres_per_unit = 1.0;
  } else {
    throw fail("header", "Units is '" + trial.units_in_file + "'; readable units are mm, cm and m");
  }

  // line 4: Frame#, Time, labels
  const std::string_view label_line = lines[kLabelLine - 1];
  std::vector<std::string_view> label_cells =
      label_line.find('\t') != std::string_view::npos ? SplitTabs(label_line) : SplitWords(label_line);
  label_cells.erase(std::remove(label_cells.begin(), label_cells.end(), std::string_view()),
                    label_cells.end());
  if (label_cells.size() < 2 || Lower(label_cells[0]).rfind("frame", 0) != 0) {
    throw fail("line 4", "does not start with Frame# and Time: not a TRC label line");
  }
  for (std::size_t i = 2; i < label_cells.size(); ++i) trial.labels.emplace_back(label_cells[i]);
  const int num_markers = trial.num_markers();
  if (const auto declared = header_number("nummarkers"); declared && *declared != num_markers) {
    warnings.push_back("NumMarkers is " + Number(*declared) + " but line 4 has " +
                       std::to_string(num_markers) + " labels; used the labels");
  }

  // data rows: the first line whose first cell is a number starts them (line 5 names columns)
  const Eigen::Matrix3d R = options.y_up_to_z_up ? YUpToZUpRotation() : Eigen::Matrix3d::Identity();
  const std::size_t cells_per_row = 2 + 3 * static_cast<std::size_t>(num_markers);
  // what the rows decode to is bounded by what the file holds: a marker costs at least 3 bytes of
  // text (three separators when missing) and 24 bytes decoded, so a real file decodes to less than
  // 8 times its size (the budget allows twice that); rows far shorter than the labels (a header naming many markers over rows of
  // a cell or two) could otherwise take gigabytes from a small file
  const std::size_t bytes_per_row = sizeof(double) * cells_per_row;
  const std::size_t decoded_budget = (std::size_t{64} << 20) + 16 * text.size();
  std::vector<long long> frame_numbers;
  int short_rows = 0;
  int long_rows = 0;
  int bad_cells = 0;
  int skipped_lines = 0;
  bool data_started = false;
  for (std::size_t li = kLabelLine; li < lines.size(); ++li) {
    const std::string_view line = lines[li];
    if (Trim(line).empty()) continue;
    const std::vector<std::string_view> cells =
        line.find('\t') != std::string_view::npos ? SplitTabs(line) : SplitWords(line);
    if (cells.empty()) continue;  // only other white space (a vertical tab, a form feed): blank too
    const auto frame_number = ParseNumber(cells[0]);
    if (!frame_number || !std::isfinite(*frame_number)) {
      if (data_started) ++skipped_lines;
      continue;  // the X1 Y1 Z1 line, or a line that is not a data row
    }
    data_started = true;
    if ((frame_numbers.size() + 1) * bytes_per_row > decoded_budget) {
      throw fail("line " + std::to_string(li + 1),
                 "the data rows would decode to more than " + std::to_string(decoded_budget >> 20) + " MB for " +
                     std::to_string(text.size()) + " bytes of text: line 4 names " + std::to_string(num_markers) +
                     " markers but the rows hold far fewer (this row has " + std::to_string(cells.size()) + " cells)");
    }
    frame_numbers.push_back(static_cast<long long>(
        std::clamp(*frame_number, -1e15, 1e15)));

    // cells beyond the row's last are missing markers; extra non-blank cells are reported
    std::size_t used = std::min(cells.size(), cells_per_row);
    if (cells.size() < cells_per_row) ++short_rows;
    if (std::any_of(cells.begin() + static_cast<std::ptrdiff_t>(used), cells.end(),
                    [](std::string_view c) { return !c.empty(); })) {
      ++long_rows;
    }
    Eigen::Matrix3Xd frame(3, num_markers);
    for (int m = 0; m < num_markers; ++m) {
      Eigen::Vector3d p_file = Eigen::Vector3d::Zero();
      bool seen = true;
      for (int k = 0; k < 3; ++k) {
        const std::size_t c = 2 + 3 * static_cast<std::size_t>(m) + static_cast<std::size_t>(k);
        const std::optional<double> v = c < used ? ParseNumber(cells[c]) : std::nullopt;
        if (!v) {
          if (c < used && !cells[c].empty()) ++bad_cells;
          seen = false;
        } else {
          p_file[k] = *v;
        }
      }
      if (seen && !p_file.allFinite()) seen = false;
      frame.col(m) = seen ? Eigen::Vector3d(R * (p_file * metres_per_unit))
                          : Eigen::Vector3d::Constant(kMissing);
    }
    trial.frames.push_back(std::move(frame));
  }

  // frame numbers against the header
  const int rows = trial.num_frames();
  if (rows > 0) {
    trial.first_frame = static_cast<int>(std::clamp<long long>(frame_numbers.front(), -0x7FFFFFFF, 0x7FFFFFFF));
  }
  int jumps = 0;
  for (std::size_t i = 1; i < frame_numbers.size(); ++i) {
    if (frame_numbers[i] != frame_numbers[i - 1] + 1) ++jumps;
  }
  if (jumps > 0) {
    warnings.push_back("Frame# is not consecutive in " + std::to_string(jumps) +
                       " places (frames " + std::to_string(frame_numbers.front()) + ".." +
                       std::to_string(frame_numbers.back()) + " in " + std::to_string(rows) +
                       " rows)");
  }
  const auto num_frames = header_number("numframes");
  if (!num_frames) {
    warnings.push_back("NumFrames is absent; read " + std::to_string(rows) + " data rows");
  } else if (*num_frames != rows) {
    warnings.push_back("NumFrames is " + Number(*num_frames) + " but the file has " +
                       std::to_string(rows) + " data rows; read the rows");
  }
  const auto orig_frames = header_number("orignumframes");
  const auto orig_rate = header_number("origdatarate");
  if (orig_frames && rows > *orig_frames && (!orig_rate || *orig_rate == trial.rate_hz)) {
    warnings.push_back("OrigNumFrames is " + Number(*orig_frames) + ", fewer than the " +
                       std::to_string(rows) + " rows at the same rate: the header is inconsistent");
  }
  if (short_rows > 0) {
    warnings.push_back(std::to_string(short_rows) +
                       " data rows end before their last marker; read the absent cells as missing");
  }
  if (long_rows > 0) {
    warnings.push_back(std::to_string(long_rows) + " data rows have more cells than " +
                       std::to_string(num_markers) + " markers; ignored the extra cells");
  }
  if (bad_cells > 0) {
    warnings.push_back(std::to_string(bad_cells) + " cells are not numbers; read them as missing");
  }
  if (skipped_lines > 0) {
    warnings.push_back(std::to_string(skipped_lines) +
                       " lines among the data rows do not start with a frame number; skipped them");
  }
  return trial;
}

MarkerTrial ReadTrc(const std::string& path, const TrcOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw CaptureFileError(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CaptureFileError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CaptureFileError(path + ": read error");
  return ReadTrcText(text.str(), path, options);
}

}  // namespace mimic
