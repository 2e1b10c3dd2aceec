#include "core/resources/resource_path.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace mimic {
namespace {

// The only place the build-time source tree and the configured install prefix are named
// (core/CMakeLists.txt sets them for this file).
#if !defined(MIMIC_BUILD_SOURCE_DIR) || !defined(MIMIC_INSTALL_RESOURCE_DIR)
#error "MIMIC_BUILD_SOURCE_DIR and MIMIC_INSTALL_RESOURCE_DIR must be defined for resource_path.cc"
#endif

// Whether `root` holds DB's model, the one resource every mimic program needs.
bool HoldsResources(const std::filesystem::path& root) {
  std::error_code ec;
  return std::filesystem::is_regular_file(root / "sim" / "db" / "db.urdf", ec);
}

// <prefix>/share/mimic for an executable at <prefix>/bin/<name>, or empty.
std::string ExecutableRelativeRoot() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || !exe.has_parent_path()) return {};
  const std::filesystem::path bin = exe.parent_path();
  if (bin.filename() != "bin") return {};
  const std::filesystem::path share = bin.parent_path() / "share" / "mimic";
  return HoldsResources(share) ? share.string() : std::string();
}

std::string FoundRoot() {
  if (std::string root = ExecutableRelativeRoot(); !root.empty()) return root;
  if (HoldsResources(MIMIC_BUILD_SOURCE_DIR)) return MIMIC_BUILD_SOURCE_DIR;
  return MIMIC_INSTALL_RESOURCE_DIR;
}

}  // namespace

std::string ResourceRoot() {
  if (const char* env = std::getenv("MIMIC_RESOURCE_DIR"); env && *env) {
    std::string root(env);
    while (root.size() > 1 && root.back() == '/') root.pop_back();
    return root;
  }
  static const std::string found = FoundRoot();
  return found;
}

std::string ResourcePath(std::string_view relative) {
  std::string path = ResourceRoot();
  path += '/';
  path += relative;
  return path;
}

}  // namespace mimic
