// mosaic_fuzz_corpus --write-corpus DIR: the seed samples of the wire targets,
// DIR/wire_<vendor>/<Type>_<case> (the type byte, then the vendor's bytes):
// for every type a sample with every field set (sizes of the shipped tasks,
// this run's run_id "run") and one with every sequence and string empty.
// tests/fuzz/corpus/ holds its output (checked in; rerun after an IDL change).
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "wire_target.hpp"

namespace {

using namespace mosaic;
namespace fs = std::filesystem;

// Fills every field of m by kind: strings "run" (run_id) or a word, sequences of n values, numbers a small pattern.
struct Fill {
  size_t n;
  int counter = 0;
  void operator()(const char* field, std::string& s) { s = std::strcmp(field, "run_id") == 0 ? "run" : n ? "x" : ""; }
  void operator()(const char*, std::vector<double>& v) { v.assign(n, 0.25 * ++counter); }
  void operator()(const char*, std::vector<std::string>& v) { v.assign(n ? 4 : 0, "m"); }
  void operator()(const char*, bool& b) { b = n == 0; }
  void operator()(const char*, double& d) { d = 0.5 * ++counter; }
  template <class I>
  void operator()(const char*, I& i) { i = static_cast<I>(n ? 1 + ++counter % 3 : 0); }
};

template <size_t I = 0>
void write_all(bridge::wire::Vendor v, const fs::path& dir) {
  if constexpr (I < fuzz::kTypes) {
    using M = std::tuple_element_t<I, fuzz::Messages>;
    for (size_t n : {size_t{0}, size_t{1}, size_t{2}, size_t{4}}) {
      M m;
      Fill fill{n};
      msg::for_each_field(m, fill);
      std::vector<uint8_t> bytes = bridge::wire::encode(v, I, &m);
      bytes.insert(bytes.begin(), static_cast<uint8_t>(I));
      std::ofstream(dir / (std::string(M::kName) + "_" + std::to_string(n)), std::ios::binary)
          .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      M back;
      if (!bridge::wire::decode(v, I, bytes.data() + 1, bytes.size() - 1, &back) || !(back == m)) {
        std::fprintf(stderr, "mosaic_fuzz_corpus: %s does not round-trip\n", M::kName);
        std::exit(1);
      }
    }
    write_all<I + 1>(v, dir);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || std::strcmp(argv[1], "--write-corpus") != 0) {
    std::fprintf(stderr, "usage: mosaic_fuzz_corpus --write-corpus DIR\n");
    return 2;
  }
  for (auto [v, name] : {std::pair{bridge::wire::Vendor::fastdds, "wire_fastdds"}, std::pair{bridge::wire::Vendor::cyclonedds, "wire_cyclonedds"}}) {
    const fs::path dir = fs::path(argv[2]) / name;
    fs::create_directories(dir);
    write_all(v, dir);
  }
  return 0;
}
