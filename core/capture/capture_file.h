#pragma once
/// Reading a capture file of either supported format, chosen by its extension.

#include <string>

#include "core/capture/marker_trial.h"
#include "core/capture/trc_reader.h"

namespace mimic {

/// Reads `path` with the C3D reader (extension .c3d) or the TRC reader (.trc), case-insensitive;
/// `trc_options` applies to TRC files only. Throws CaptureFileError for any other extension (the
/// message names the file and the extensions known) and whatever the chosen reader throws.
MarkerTrial ReadCaptureFile(const std::string& path, const TrcOptions& trc_options = {});

}  // namespace mimic
