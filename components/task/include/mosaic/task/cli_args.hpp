// Command-line helpers shared by the library runners (mosaic_pendulum,
// mosaic_walker): every bad argument ends the program with exit status 2 and
// one line naming the option.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

namespace mosaic::cli {

[[noreturn]] inline void usage_error(const std::string& program, const std::string& msg) {
  std::cerr << program << ": " << msg << " (see --help)\n";
  std::exit(2);
}

inline int parse_int(const std::string& program, const std::string& opt, const std::string& v, int min) {
  try {
    size_t pos = 0;
    const long x = std::stol(v, &pos);
    if (pos == v.size() && x >= min && x <= 1000000) return static_cast<int>(x);
  } catch (...) {
  }
  usage_error(program, opt + " expects an integer >= " + std::to_string(min) + " and <= 1000000, got '" + v + "'");
}

inline double parse_positive(const std::string& program, const std::string& opt, const std::string& v) {
  try {
    size_t pos = 0;
    const double x = std::stod(v, &pos);
    if (pos == v.size() && std::isfinite(x) && x > 0) return x;
  } catch (...) {
  }
  usage_error(program, opt + " expects a positive number, got '" + v + "'");
}

/// Creates dir and proves it is writable, before any work is done.
inline void check_output_dir(const std::string& program, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) usage_error(program, "--out " + dir.string() + ": cannot create the folder (" + ec.message() + ")");
  const auto probe = dir / (".write-test." + std::to_string(::getpid()));
  {
    std::ofstream f(probe);
    if (!f) usage_error(program, "--out " + dir.string() + ": the folder is not writable");
  }
  std::filesystem::remove(probe, ec);
}

/// The output folder of a run given --out `out` and --resume `resume`
/// (either may be absent): --resume DIR continues the run in DIR, so --out,
/// if given too, must name the same folder, and DIR must exist.
inline std::string output_folder(const std::string& program, const std::optional<std::string>& out,
                                 const std::optional<std::string>& resume, const std::string& fallback) {
  if (!resume) return out.value_or(fallback);
  if (out && std::filesystem::path(*out) != std::filesystem::path(*resume))
    usage_error(program, "--resume " + *resume + " continues the run in that folder; drop --out or give the same folder");
  std::error_code ec;
  if (!std::filesystem::is_directory(*resume, ec)) usage_error(program, "--resume " + *resume + ": no such folder");
  return *resume;
}

}  // namespace mosaic::cli
