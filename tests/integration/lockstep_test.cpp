// Lock-step component runs give exactly the library runner's numbers:
// trials.csv is bit-identical between mosaic_pendulum, the single-process
// container, the distributed launch on Cyclone DDS, on Fast DDS, and the
// mixed-vendor launch (plant on Fast DDS, learners on Cyclone DDS). Killing
// the arbiter mid-run ends the run naming it, after the plant reports
// deadline misses; nothing is left running. All on loopback, each test on
// its own domain id.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path temp(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("mosaic-lockstep-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

int sh(const std::string& cmd) {
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

int count_processes(const std::string& pattern) {
  FILE* f = ::popen(("pgrep -fc -- '" + pattern + "'").c_str(), "r");
  int n = 0;
  if (f) {
    if (std::fscanf(f, "%d", &n) != 1) n = 0;
    ::pclose(f);
  }
  return n;
}

const std::string kSource = MOSAIC_SOURCE_DIR;

/// The library runner's trials.csv for --quick --seeds 2, computed once.
const std::string& reference() {
  static const std::string ref = [] {
    const fs::path out = temp("reference");
    EXPECT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 2 --out " +
                 out.string() + " > /dev/null"),
              0);
    return slurp(out / "trials.csv");
  }();
  return ref;
}

void expect_identical_launch(const std::string& file, const std::string& extra, int domain) {
  const fs::path out = temp("launch-" + std::to_string(domain));
  const std::string log = (out / "launch.log").string();
  const int rc = sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/" + file +
                    " --quick --seeds 2 --domain " + std::to_string(domain) + " --out " + out.string() + " " + extra + " > " +
                    log + " 2>&1");
  ASSERT_EQ(rc, 0) << slurp(log);
  const std::string trials = slurp(out / "trials.csv");
  ASSERT_FALSE(reference().empty());
  EXPECT_EQ(trials, reference()) << file << " " << extra << " differs from the library runner";
  EXPECT_NE(slurp(out / "summary.json").find("\"deadline_misses\": 0"), std::string::npos);
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain)), 0);
}

}  // namespace

TEST(LockStep, SingleProcessContainerMatchesTheLibraryRunner) {
  expect_identical_launch("pendulum_single_process.yaml", "", 41);
}

TEST(LockStep, DistributedOnCycloneDdsMatchesTheLibraryRunner) {
  expect_identical_launch("pendulum_distributed.yaml", "--dds cyclonedds", 42);
}

TEST(LockStep, DistributedOnFastDdsMatchesTheLibraryRunner) {
  expect_identical_launch("pendulum_distributed.yaml", "--dds fastdds", 43);
}

TEST(LockStep, MixedVendorMatchesTheLibraryRunner) { expect_identical_launch("pendulum_mixed_vendor.yaml", "", 44); }

TEST(LockStep, KillingTheArbiterEndsTheRunNamingIt) {
  const fs::path out = temp("killed");
  const std::string log = (out / "launch.log").string();
  const std::string cmd = std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/tests/integration/pendulum_killed.yaml --domain 45 --seeds 1 --out " +
                          out.string() + " > " + log + " 2>&1";
  std::thread launcher([&] { EXPECT_NE(sh("timeout 120 " + cmd), 0); });
  // Wait until the run is under way, then kill the arbiter's container.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (slurp(log).find("[plant] mosaic_container: 1 component(s) ready") == std::string::npos &&
         std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(sh("pkill -KILL -f -- '[m]osaic_container.*--process arbiter.*--domain 45'"), 0);
  launcher.join();
  const std::string text = slurp(log);
  EXPECT_NE(text.find("process 'arbiter' was killed by signal 9"), std::string::npos) << text;
  EXPECT_NE(text.find("missed its 0.2 s deadline"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain 45"), 0);
}
