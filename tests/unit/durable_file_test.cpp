// The learned-state files' shared writer (mosaic/task/durable_file.hpp):
// numbers that read back bit for bit, and a write that leaves either the old
// file or the whole new one, never a temporary file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>

#include "../support/shell.hpp"
#include "../support/text_files.hpp"
#include "mosaic/task/durable_file.hpp"

namespace fs = std::filesystem;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Files in `dir` whose names start with ".<name>.tmp" (what a write leaves behind on failure).
int temporaries(const fs::path& dir, const std::string& name) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().rfind("." + name + ".tmp", 0) == 0;
  return n;
}

}  // namespace

TEST(DurableFile, HexFloatsReadBackToTheSameBits) {
  for (const double v : {0.0, -0.0, 1.0 / 3.0, -2.5e-310 /* subnormal */, 1.7976931348623157e308,
                         std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(), 6.02214076e23}) {
    const std::string text = mosaic::hex_float(v);
    EXPECT_TRUE(same_bits(std::strtod(text.c_str(), nullptr), v)) << text;
  }
  EXPECT_TRUE(std::isnan(std::strtod(mosaic::hex_float(std::nan("")).c_str(), nullptr)));
  EXPECT_EQ(mosaic::hex_float(1.0), "0x1p+0");
}

TEST(DurableFile, AWriteReplacesTheWholeFileAndLeavesNoTemporary) {
  const fs::path p = mosaic::test::write_text("durable", "state.txt", "the old contents, longer than the new\n");
  EXPECT_EQ(mosaic::write_file_atomically_or_why(p.string(), "new\n"), "");
  EXPECT_EQ(mosaic::test::slurp(p), "new\n");
  EXPECT_EQ(temporaries(p.parent_path(), p.filename().string()), 0);
}

TEST(DurableFile, AFailedWriteNamesTheFileAndLeavesTheOldOne) {
  // A folder where the file should be: the rename fails after the temporary
  // file was written, so the temporary must go and the folder stay.
  const fs::path dir = mosaic::test::scratch(fs::path(::testing::TempDir()) / ("durable-" + std::to_string(::getpid()) + "-dir"));
  fs::create_directories(dir / "taken" / "inside");
  const std::string why = mosaic::write_file_atomically_or_why((dir / "taken").string(), "text\n");
  EXPECT_NE(why.find((dir / "taken").string() + ": rename failed: "), std::string::npos) << why;
  EXPECT_TRUE(fs::is_directory(dir / "taken" / "inside"));
  EXPECT_EQ(temporaries(dir, "taken"), 0);
  // No folder at all: the temporary file cannot be made; the message names it.
  const std::string none = mosaic::write_file_atomically_or_why((dir / "missing" / "f.txt").string(), "text\n");
  EXPECT_NE(none.find((dir / "missing" / ".f.txt.tmp.").string()), std::string::npos) << none;
  EXPECT_NE(none.find("cannot write: No such file or directory"), std::string::npos) << none;
  fs::remove_all(dir);
}
