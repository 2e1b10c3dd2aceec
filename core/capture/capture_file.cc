#include "core/capture/capture_file.h"

#include <cctype>
#include <filesystem>

#include "core/capture/c3d_reader.h"

namespace mimic {

MarkerTrial ReadCaptureFile(const std::string& path, const TrcOptions& trc_options) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".c3d") return ReadC3d(path);
  if (extension == ".trc") return ReadTrc(path, trc_options);
  throw CaptureFileError(path + ": " +
                         (extension.empty() ? std::string("no file extension")
                                            : "unknown capture file type '" + extension + "'") +
                         "; mimic reads .c3d and .trc files");
}

}  // namespace mimic
