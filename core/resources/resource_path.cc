#include "core/resources/resource_path.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace mimic {
namespace {

// The only place the build-time source tree is named (core/CMakeLists.txt sets it for this file).
#ifndef MIMIC_BUILD_SOURCE_DIR
#error "MIMIC_BUILD_SOURCE_DIR must be defined for resource_path.cc"
#endif

std::string InstalledRoot() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || !exe.has_parent_path()) return {};
  const std::filesystem::path bin = exe.parent_path();
  if (bin.filename() != "bin") return {};
  const std::filesystem::path share = bin.parent_path() / "share" / "mimic";
  return std::filesystem::is_directory(share, ec) ? share.string() : std::string();
}

}  // namespace

std::string ResourceRoot() {
  if (const char* env = std::getenv("MIMIC_RESOURCE_DIR"); env && *env) {
    std::string root(env);
    while (root.size() > 1 && root.back() == '/') root.pop_back();
    return root;
  }
  static const std::string installed = InstalledRoot();
  if (!installed.empty()) return installed;
  return MIMIC_BUILD_SOURCE_DIR;
}

std::string ResourcePath(std::string_view relative) {
  std::string path = ResourceRoot();
  path += '/';
  path += relative;
  return path;
}

}  // namespace mimic
