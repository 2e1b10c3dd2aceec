#pragma once
/// Writing a MarkerTrial as a C3D file: header in block 1, parameters from block 2, point data
/// after them; no analog data. Coordinates are written in millimetres (POINT:UNITS "mm"); a marker
/// not seen (NaN) is written as (0, 0, 0) with residual word -1, a seen one with residual 0 (a seen
/// marker exactly at the origin reads back as missing: see c3d_reader.h).
///
/// Parameters written: POINT:USED, SCALE, RATE, DATA_START, FRAMES (the frame count, saturated at
/// 65535), LONG_FRAMES (float, only past 65535 frames), UNITS, LABELS (+ LABELS2, ... per 255
/// labels), DESCRIPTIONS (+ DESCRIPTIONS2, ..., when the trial has any), ANALOG:USED = 0,
/// ANALOG:RATE, TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (32-bit first and last frame numbers),
/// MANUFACTURER:COMPANY / SOFTWARE.

#include <cstdint>
#include <string>
#include <vector>

#include "core/capture/c3d_format.h"
#include "core/capture/marker_trial.h"

namespace mimic {

/// How to encode the file.
struct C3dWriteOptions {
  /// Byte order and float format: Intel (little-endian IEEE), DEC (VAX F floats) or MIPS
  /// (big-endian IEEE).
  C3dProcessor processor = C3dProcessor::kIntel;
  /// Float samples, or 16-bit integers times the scale.
  C3dStorage storage = C3dStorage::kFloat;
  /// Millimetres per integer step (POINT:SCALE). 0 picks the largest absolute coordinate / 32000,
  /// the C3D manual's rule (0.1 mm for a trial with no seen marker). For float storage it is only
  /// recorded (negated, as the format wants) to scale residuals. Must be >= 0 and finite.
  double scale_mm = 0.0;
};

/// The bytes of `trial` as a C3D file (a whole number of 512-byte blocks). Throws CaptureFileError
/// (naming trial.source) when the trial cannot be written: a frame that is not 3 x num_markers,
/// rate not finite and positive, first_frame < 0, more than 65535 markers, a label or description
/// longer than 255 characters, a bad scale_mm, a coordinate beyond the float range, or (int16)
/// a coordinate that does not fit in 16 bits at scale_mm.
std::vector<std::uint8_t> EncodeC3d(const MarkerTrial& trial, const C3dWriteOptions& options = {});

/// Writes `trial` to `path` atomically: into a new temporary file beside it, synced, then renamed
/// over `path`, so `path` is never half-written. Throws CaptureFileError as EncodeC3d does, or
/// naming `path` when it cannot be written (the temporary file is removed).
void WriteC3d(const MarkerTrial& trial, const std::string& path, const C3dWriteOptions& options = {});

}  // namespace mimic
