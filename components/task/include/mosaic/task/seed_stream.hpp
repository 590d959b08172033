// Independent random streams of one seed: every random number a run draws
// comes from seed_stream(seed, stream), so each seed is fully determined by
// its number and the components of a distributed run draw exactly what the
// library runner draws. Which stream serves what is the task's (see
// sim/<task>/).
#pragma once

#include <random>

namespace mosaic {

/// The random stream `stream` of seed `seed`.
inline std::mt19937_64 seed_stream(int seed, int stream) {
  std::seed_seq seq{static_cast<unsigned>(seed), static_cast<unsigned>(stream), 0x6d6f73u};
  return std::mt19937_64(seq);
}

}  // namespace mosaic
