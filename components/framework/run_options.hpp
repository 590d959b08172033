// The run options the launcher passes to every container and the container
// reads (--seeds, --first-seed, --tau, --domain, ...), checked in one place
// with stated bounds, so `mosaic launch` refuses a bad value once, before it
// starts any process, with the same words the container would use.
#pragma once

#include <string>

namespace mosaic {

/// Upper bounds on what a command line can size (checked before anything is allocated).
inline constexpr int kMaxSeeds = 10000;
inline constexpr int kMaxPipelines = 256;
/// --observers: readers outside the run (monitors, rclpy recorders) a plant waits for.
inline constexpr int kMaxObservers = 64;
inline constexpr int kMaxThreads = 256;
/// DDS domain ids 0..232 (the RTPS port formula's range); ids above about
/// 101 can meet Linux's ephemeral ports (a run there may stall at start).
inline constexpr int kMaxDomain = 232;

/// True when `option` takes a value.
bool run_option_takes_value(const std::string& option);
/// "" when `value` is valid for `option`, else "OPTION: problem" in one line.
std::string check_run_option(const std::string& option, const std::string& value);

/// --pipeline "j" or "j-k" (0 <= j <= k < kMaxPipelines) into [first, last]; false when it is neither.
bool parse_pipeline_share(const std::string& text, int& first, int& last);

}  // namespace mosaic
