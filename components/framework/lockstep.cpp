#include "lockstep.hpp"

#include <algorithm>

namespace mosaic {

bridge::Qos lockstep_qos() { return *bridge::qos_profile("lockstep"); }

bridge::Qos trial_summary_qos() { return *bridge::qos_profile("lockstep_log"); }

std::pair<int, int> pipeline_seeds(int first_seed, int seeds, int j, int pipelines) {
  const int base = seeds / pipelines, extra = seeds % pipelines;
  const int count = base + (j < extra ? 1 : 0);
  const int first = first_seed + j * base + std::min(j, extra);
  return {first, count};
}

std::string pipeline_topic(const std::string& name, int j, int pipelines) {
  return pipelines > 1 ? "p" + std::to_string(j) + "/" + name : name;
}

}  // namespace mosaic
