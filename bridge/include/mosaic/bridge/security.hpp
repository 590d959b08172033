// DDS Security credentials on disk, vendor-neutral: a folder made by
// launch_scripts/make_security (or laid out the same way by hand):
//   DIR/identity_ca.pem  DIR/permissions_ca.pem  DIR/governance.p7s
//   DIR/<identity>/cert.pem  DIR/<identity>/key.pem  DIR/<identity>/permissions.p7s
// An identity is one DDS participant, i.e. one mosaic_container process:
// DDS Security authenticates participants, not the components inside them.
#pragma once

#include <string>

#include "mosaic/bridge/backend.hpp"

namespace mosaic::bridge {

/// The files of `identity` under `dir`, as absolute paths. Throws
/// BridgeError naming the first missing or unreadable file, or a bad identity name.
SecurityConfig security_files(const std::string& dir, const std::string& identity);

/// "" when `dir` looks like a credentials folder (its shared files are
/// readable), else one line naming what is missing (no prefix).
std::string check_security_dir(const std::string& dir);

}  // namespace mosaic::bridge
