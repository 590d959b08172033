// A YAML loader under libFuzzer. The loaders take a path, so the input is
// written to a file in a folder of its own; the loader must then return, or
// throw a std::runtime_error whose message is one line naming the file
// ("/path:line: key: problem", or "/path: problem" where no line applies).
// Anything else (another exception, a message without the file, a crash, a
// leak, an allocation over -rss_limit_mb, a hang over -timeout) is a finding:
// the target aborts, libFuzzer saves the input.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace mosaic::fuzz {

class InputFolder {
 public:
  InputFolder() {
    std::string pattern = (std::filesystem::temp_directory_path() / "mosaic_fuzz_XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::perror("mosaic fuzz: mkdtemp");
      std::abort();
    }
    dir_ = pattern;
  }
  ~InputFolder() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  const std::filesystem::path& dir() const { return dir_; }
  /// Writes `size` bytes to `name` in the folder; returns its path.
  std::string write(const char* name, const uint8_t* data, size_t size) const {
    const std::string path = (dir_ / name).string();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
      std::perror(("mosaic fuzz: " + path).c_str());
      std::abort();
    }
    return path;
  }

 private:
  std::filesystem::path dir_;
};

/// The one folder of this process (removed at exit).
inline InputFolder& input_folder() {
  static InputFolder folder;
  return folder;
}

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "mosaic fuzz: FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// True for the documented error: one line, an absolute file name first, then ": " and a reason.
inline bool names_the_file(const std::string& m) {
  if (m.empty() || m.front() != '/' || m.find('\n') != std::string::npos) return false;
  const size_t colon = m.find(": ");
  return colon != std::string::npos && colon + 2 < m.size();
}

/// Writes the input to `name` and calls load(path), judging how it ends.
template <class Load>
int load_input(const char* name, const uint8_t* data, size_t size, Load&& load) {
  const std::string path = input_folder().write(name, data, size);
  try {
    load(path);
  } catch (const std::runtime_error& e) {
    if (!names_the_file(e.what())) finding(std::string("error message does not name the file in one line: '") + e.what() + "'");
  } catch (const std::exception& e) {
    finding(std::string("undocumented exception (not std::runtime_error): ") + e.what());
  } catch (...) {
    finding("a thrown non-std::exception");
  }
  return 0;
}

}  // namespace mosaic::fuzz
