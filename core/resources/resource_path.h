#pragma once
/// Where mimic's run-time resources are (DB's URDF and limits, the QoS profiles, the marker sets,
/// the IDL, the plotting scripts), named by their path relative to the resource root, which has the
/// layout of the source tree (`sim/db/db.urdf`, `nodes/qos/mimic_qos.xml`, `core/markersets/`).
///
/// The root, first match wins:
///   1. $MIMIC_RESOURCE_DIR, when set and not empty (an override; not checked for contents);
///   2. `<prefix>/share/mimic`, where the running executable is `<prefix>/bin/<name>` and that folder
///      exists (an installed tree);
///   3. the source tree this library was built from (a build tree).

#include <string>
#include <string_view>

namespace mimic {

/// The resource root (see the file comment), without a trailing slash.
std::string ResourceRoot();

/// ResourceRoot() + "/" + relative. Does not check that the file exists.
std::string ResourcePath(std::string_view relative);

}  // namespace mimic
