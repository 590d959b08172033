#include "mosaic/bridge/security.hpp"

#include <filesystem>
#include <fstream>

#include "mosaic/bridge/node.hpp"

namespace mosaic::bridge {

namespace {

namespace fs = std::filesystem;

/// The absolute path of dir/name, or "" with `problem` set when it is not a readable file.
std::string readable(const fs::path& dir, const std::string& name, std::string& problem) {
  const fs::path p = fs::absolute(dir / name).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec) || !std::ifstream(p).good()) {
    problem = p.string() + " is not a readable file";
    return "";
  }
  return p.string();
}

}  // namespace

std::string check_security_dir(const std::string& dir) {
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec))
    return "'" + dir + "' is not a folder of credentials (make one with launch_scripts/mosaic security make DIR)";
  std::string problem;
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s"})
    if (readable(dir, f, problem).empty()) return problem;
  return "";
}

SecurityConfig security_files(const std::string& dir, const std::string& identity) {
  if (const std::string problem = check_security_dir(dir); !problem.empty()) throw BridgeError("security: " + problem);
  if (identity.empty() || identity.find('/') != std::string::npos || identity == "." || identity == "..")
    throw BridgeError("security: '" + identity + "' is not an identity name");
  SecurityConfig s;
  std::string problem;
  const fs::path id = fs::path(dir) / identity;
  s.identity_ca = readable(dir, "identity_ca.pem", problem);
  s.permissions_ca = readable(dir, "permissions_ca.pem", problem);
  s.governance = readable(dir, "governance.p7s", problem);
  s.identity_certificate = readable(id, "cert.pem", problem);
  if (s.identity_certificate.empty())
    throw BridgeError("security: " + problem + " (no identity '" + identity + "' in " + dir +
                      ": make_security makes one per process name)");
  s.private_key = readable(id, "key.pem", problem);
  s.permissions = readable(id, "permissions.p7s", problem);
  if (s.private_key.empty() || s.permissions.empty()) throw BridgeError("security: " + problem);
  return s;
}

}  // namespace mosaic::bridge
