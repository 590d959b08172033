// The point mass, a task written only against the public task interface:
// MOSAIC-MR learns it (late blocks beat early ones in every sub-environment),
// and the generic components run it with the library's numbers: trials.csv
// of the container in one process and of the four-process launch on Cyclone
// DDS and on Fast DDS equals mosaic_point_mass's byte for byte. Loopback
// only, each run on its own domain (86-88; test_python_plant.py uses 89);
// every process started here has ended when a test returns.
#include <gtest/gtest.h>

#include "../../support/shell.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "point_mass.hpp"

namespace {
// Measured gains of the last round over the first (point_mass.yaml): seed 0
// 3.15, seed 1 2.32 (cumulative reward per trial); a bit under half the
// smaller is asserted.
constexpr double kMargin = 1.0;
}  // namespace

namespace fs = std::filesystem;
using namespace mosaic;

namespace {

const std::string kDir = POINT_MASS_DIR;

using mosaic::test::count_processes;
using mosaic::test::sh;
using mosaic::test::slurp;
fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-point-mass", name); }

/// mosaic_point_mass's trials.csv for point_mass.yaml, computed once.
const std::string& reference() {
  static const std::string ref = [] {
    const fs::path out = temp("reference");
    EXPECT_EQ(sh(std::string(POINT_MASS_BIN) + " --config " + kDir + "/point_mass.yaml --out " + out.string() + " > /dev/null"), 0);
    return slurp(out / "trials.csv");
  }();
  return ref;
}

void expect_identical_launch(const std::string& file, const std::string& extra, int domain) {
  const fs::path out = temp("launch-" + std::to_string(domain));
  const std::string log = (out / "launch.log").string();
  // A namespace of this process's own: the same test of another checkout on
  // this machine (same domain) must not share the run's topics.
  const int rc = sh("timeout 200 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kDir + "/" + file + " --domain " +
                    std::to_string(domain) + " --ns point_mass_t" + std::to_string(getpid()) + " --out " + out.string() + " " + extra +
                    " > " + log + " 2>&1");
  ASSERT_EQ(rc, 0) << slurp(log);
  ASSERT_FALSE(reference().empty());
  EXPECT_EQ(slurp(out / "trials.csv"), reference()) << file << " " << extra << " differs from mosaic_point_mass";
  EXPECT_NE(slurp(out / "summary.json").find("\"deadline_misses\": 0"), std::string::npos) << slurp(out / "summary.json");
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain)), 0);
}

}  // namespace

// The learner improves: per seed, the mean cumulative reward of the last
// round of the schedule (its last four blocks, one per sub-environment) is
// above the first round's (before and while the value modules learn) by
// kMargin. Per sub-environment the last block does not always beat the
// first (README "Adding your own plant" gives the numbers).
TEST(PointMass, MosaicMrImprovesFromTheFirstRoundToTheLast) {
  const point_mass::Config c = point_mass::load_config(kDir + "/point_mass.yaml");
  for (int seed = c.first_seed; seed < c.first_seed + c.seeds; ++seed) {
    const auto trials = point_mass::run_seed(c, seed);
    ASSERT_EQ(static_cast<int>(trials.size()), c.trials());
    double first = 0.0, last = 0.0;
    const int round = point_mass::kSubEnvironments * c.trials_per_block;
    for (const auto& t : trials) {
      if (t.block <= point_mass::kSubEnvironments) first += t.cumulative_reward / round;
      if (t.block > c.blocks - point_mass::kSubEnvironments) last += t.cumulative_reward / round;
    }
    std::printf("seed %d: first round %.4f, last round %.4f, gain %.4f\n", seed, first, last, last - first);
    EXPECT_GT(last, first + kMargin) << "seed " << seed << ": first round " << first << ", last round " << last;
  }
}

TEST(PointMass, InitialStatesFollowTheDocumentedGenerator) {
  // splitmix64's published first outputs for state 0 (and so seed 0, trial 0).
  EXPECT_EQ(point_mass::splitmix64(0), 0xe220a8397b1dcdafULL);
  const point_mass::Config c;
  const Eigen::Vector2d x = point_mass::initial_state(c, 0, 0);
  EXPECT_EQ(x[0], c.initial_position_range * (2.0 * (static_cast<double>(0xe220a8397b1dcdafULL >> 11) * 0x1p-53) - 1.0));
  EXPECT_LE(std::abs(x[0]), c.initial_position_range);
  EXPECT_LE(std::abs(x[1]), c.initial_velocity_range);
}

TEST(PointMass, LibraryRunnerRejectsAFileForAnotherTask) {
  const fs::path dir = temp("bad");
  std::ofstream(dir / "bad.yaml") << "task: pendulum\n";
  const std::string log = (dir / "log").string();
  EXPECT_EQ(sh(std::string(POINT_MASS_BIN) + " --config " + (dir / "bad.yaml").string() + " --out " + (dir / "out").string() +
               " > " + log + " 2>&1"),
            2);
  EXPECT_NE(slurp(log).find("bad.yaml:1"), std::string::npos) << slurp(log);
  EXPECT_FALSE(fs::exists(dir / "out" / "trials.csv"));
}

TEST(PointMass, SingleProcessContainerMatchesTheLibrary) { expect_identical_launch("point_mass_single_process.yaml", "", 86); }

TEST(PointMass, DistributedOnCycloneDdsMatchesTheLibrary) {
  expect_identical_launch("point_mass_distributed.yaml", "--dds cyclonedds", 87);
}

TEST(PointMass, DistributedOnFastDdsMatchesTheLibrary) {
  expect_identical_launch("point_mass_distributed.yaml", "--dds fastdds", 88);
}
