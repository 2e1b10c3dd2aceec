#pragma once
// The DDS Security files of a test: tools/security/make_certs.sh run into a directory (a CA, the
// governance and, per identity, a certificate and signed permissions).
#include <cstdlib>
#include <string>
#include <vector>

namespace mimic::nodes {

/// Runs tools/security/make_certs.sh DIR [IDENTITY ...] (all of roles.txt when `identities` is
/// empty); false when it fails (its output is in DIR.log).
inline bool MakeSecurityFiles(const std::string& dir, const std::vector<std::string>& identities = {}) {
  std::string command = "bash '" + std::string(MIMIC_SOURCE_DIR) + "/tools/security/make_certs.sh' '" + dir + "'";
  for (const std::string& id : identities) command += " '" + id + "'";
  command += " >'" + dir + ".log' 2>&1";
  return std::system(command.c_str()) == 0;
}

}  // namespace mimic::nodes
