// The files a test makes under the gtest temporary folder go when it passes
// and stay, named on the output, when it fails: a run of the suite used to
// leave about 60 MB of run folders in /tmp each time.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <vector>

namespace mosaic::test {

class ScratchCleaner : public ::testing::EmptyTestEventListener {
 public:
  /// The one cleaner of this process, appended to gtest's listeners on first use.
  static ScratchCleaner& instance() {
    static ScratchCleaner* const cleaner = [] {
      auto* c = new ScratchCleaner;
      ::testing::UnitTest::GetInstance()->listeners().Append(c);  // gtest owns it from here
      return c;
    }();
    return *cleaner;
  }

  void add(const std::filesystem::path& p) {
    const std::lock_guard<std::mutex> lock(mutex_);
    paths_.push_back(p);
  }

  void OnTestEnd(const ::testing::TestInfo& info) override {
    std::vector<std::filesystem::path> paths;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      paths.swap(paths_);
    }
    for (const auto& p : paths) {
      if (info.result()->Failed()) {
        std::printf("kept for inspection: %s\n", p.c_str());
      } else {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    }
  }

 private:
  std::mutex mutex_;
  std::vector<std::filesystem::path> paths_;
};

/// `p`, a file or folder the running test makes in the gtest temporary
/// folder, to remove once the test has passed.
inline std::filesystem::path scratch(std::filesystem::path p) {
  ScratchCleaner::instance().add(p);
  return p;
}

}  // namespace mosaic::test
