// What the unit tests of file readers share: a text file under the gtest
// temporary folder, and the message of the exception a call throws.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "scratch.hpp"

namespace mosaic::test {

/// <gtest temp>/<prefix>-<pid>-<name> holding `text` (the pid keeps parallel runs apart), removed if the test passes.
inline std::filesystem::path write_text(const std::string& prefix, const std::string& name, const std::string& text) {
  const std::filesystem::path p =
      scratch(std::filesystem::path(::testing::TempDir()) / (prefix + "-" + std::to_string(::getpid()) + "-" + name));
  std::ofstream(p) << text;
  return p;
}

/// The what() of the exception `f` throws, or "(no error)".
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace mosaic::test
