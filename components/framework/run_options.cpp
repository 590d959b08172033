#include "run_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "mosaic/bridge/security.hpp"

namespace mosaic {

namespace {

/// A whole number in [lo, hi], or a problem.
std::string whole(const std::string& option, const std::string& v, long lo, long hi, long* out = nullptr) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || errno) return option + ": expected a whole number, got '" + v + "'";
  if (n < lo || n > hi) return option + ": must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v;
  if (out) *out = n;
  return "";
}

std::string positive_finite(const std::string& option, const std::string& v, double hi, const char* unit) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end) return option + ": expected a number, got '" + v + "'";
  if (!(d > 0.0) || !std::isfinite(d) || d > hi)
    return option + ": must be > 0 and at most " + std::to_string(static_cast<long>(hi)) + " " + unit + ", got " + v;
  return "";
}

}  // namespace

bool run_option_takes_value(const std::string& a) {
  return a == "--dds" || a == "--seeds" || a == "--out" || a == "--domain" || a == "--ns" || a == "--ready-timeout" || a == "--peer-timeout" ||
         a == "--first-seed" || a == "--algorithm" || a == "--tau" || a == "--config" || a == "--pipelines" ||
         a == "--executor" || a == "--threads" || a == "--security" || a == "--identity" || a == "--resume" ||
         a == "--checkpoint-every" || a == "--pipeline" || a == "--observers" || a == "--learner-step";
}

bool parse_pipeline_share(const std::string& text, int& first, int& last) {
  const auto dash = text.find('-');
  long a = 0, b = 0;
  if (!whole("", text.substr(0, dash), 0, kMaxPipelines - 1, &a).empty()) return false;
  b = a;
  if (dash != std::string::npos && !whole("", text.substr(dash + 1), 0, kMaxPipelines - 1, &b).empty()) return false;
  if (b < a) return false;
  first = static_cast<int>(a);
  last = static_cast<int>(b);
  return true;
}

std::string check_run_option(const std::string& a, const std::string& v) {
  if (a == "--seeds") return whole(a, v, 1, kMaxSeeds);
  if (a == "--first-seed") return whole(a, v, 0, 1000000000);
  if (a == "--domain") return whole(a, v, 0, kMaxDomain);
  if (a == "--pipelines") return whole(a, v, 1, kMaxPipelines);
  if (a == "--threads") return whole(a, v, 1, kMaxThreads);
  if (a == "--checkpoint-every") return whole(a, v, 0, 1000000);
  if (a == "--observers") return whole(a, v, 0, kMaxObservers);
  if (a == "--pipeline") {
    int first = 0, last = 0;
    if (!parse_pipeline_share(v, first, last))
      return a + ": expected a pipeline j or a range j-k (0 <= j <= k < " + std::to_string(kMaxPipelines) + "), got '" + v + "'";
  }
  if (a == "--resume") {
    std::error_code ec;
    if (!std::filesystem::is_directory(v, ec)) return a + ": " + v + " is not a folder (the --out of the run to continue)";
  }
  if (a == "--tau") return positive_finite(a, v, 1e4, "[s]");
  if (a == "--ready-timeout" || a == "--peer-timeout") return positive_finite(a, v, 3600, "[s]");
  if (a == "--dds" && v != "fastdds" && v != "cyclonedds") return a + ": expected fastdds or cyclonedds, got '" + v + "'";
  if (a == "--executor" && v != "single" && v != "multi") return a + ": expected single or multi, got '" + v + "'";
  if (a == "--learner-step" && v != "fused" && v != "learners" && v != "messages")
    return a + ": expected fused, learners or messages, got '" + v + "'";
  if (a == "--algorithm" && v != "mosaic-mr" && v != "flat" && v != "mmrl")
    return a + ": expected mosaic-mr, flat or mmrl, got '" + v + "'";
  if ((a == "--out" || a == "--config" || a == "--ns") && v.empty()) return a + ": must not be empty";
  if (a == "--security") {
    if (const std::string problem = bridge::check_security_dir(v); !problem.empty()) return a + ": " + problem;
  }
  if (a == "--identity" && (v.empty() || v.find('/') != std::string::npos))
    return a + ": expected a name (a folder of the --security folder), got '" + v + "'";
  if (a == "--config") {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(v, ec)) return a + ": " + v + " is not a readable file";
  }
  if (a == "--out") {
    // Writable before the run starts, not when the recorder writes at its end.
    std::error_code ec;
    std::filesystem::create_directories(v, ec);
    const std::filesystem::path probe = std::filesystem::path(v) / (".mosaic-write-test-" + std::to_string(::getpid()));
    std::FILE* f = ec ? nullptr : std::fopen(probe.c_str(), "w");
    if (!f) return a + ": cannot write into " + v + (ec ? " (" + ec.message() + ")" : "");
    std::fclose(f);
    std::filesystem::remove(probe, ec);
  }
  return "";
}

}  // namespace mosaic
