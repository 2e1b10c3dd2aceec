#pragma once
/// Where mimic's run-time resources are (DB's URDF and limits, the QoS profiles, the marker sets,
/// the IDL, the plotting scripts), named by their path relative to the resource root, which has the
/// layout of the source tree (`sim/db/db.urdf`, `nodes/qos/mimic_qos.xml`, `core/markersets/`).
///
/// The root, first match wins:
///   1. $MIMIC_RESOURCE_DIR, when set and not empty (an override; not checked for contents);
///   2. `<prefix>/share/mimic`, where the running executable is `<prefix>/bin/<name>` and that folder
///      holds DB's model (an installed executable, wherever the tree was installed or moved);
///   3. the source tree this library was built from, while it holds DB's model (a build tree);
///   4. the share/mimic of the install prefix the library was configured with (a program of another
///      project linked with an installed mimic), else that path as it is.

#include <string>
#include <string_view>

namespace mimic {

/// The resource root (see the file comment), without a trailing slash.
std::string ResourceRoot();

/// ResourceRoot() + "/" + relative. Does not check that the file exists.
std::string ResourcePath(std::string_view relative);

}  // namespace mimic
