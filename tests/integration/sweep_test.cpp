// A seed sweep spread over processes (issue 12, target 3): the `seeds` group
// of launch_scripts/pendulum_sweep.yaml is per_pipeline, so mosaic_launch
// starts one container per pipeline beside one recorder, which gathers every
// seed; the gathered trials.csv equals the library runner's byte for byte.
// Also: a launch without --ns runs in a namespace of its own (issue 14 item
// 1), and --pipeline is refused where it does not apply. The walker's sweep
// (launch_scripts/walker_sweep.yaml: the walker plant and the generic
// learners per pipeline, the walker recorder once) likewise gives the walker
// library runner's files. On loopback.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "../support/shell.hpp"

namespace fs = std::filesystem;

namespace {

using mosaic::test::count_processes;
using mosaic::test::sh;
using mosaic::test::slurp;
fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-sweep", name); }

const std::string kSource = MOSAIC_SOURCE_DIR;

}  // namespace

TEST(Sweep, ThreePipelineProcessesAndARecorderMatchTheLibraryRunner) {
  const fs::path out = temp("three");
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 3 --out " +
               (out / "library").string() + " > /dev/null"),
            0);
  const std::string log = (out / "launch.log").string();
  // No --ns: the launch's own namespace, so another session's run of this
  // test on the same domain cannot meet this one.
  ASSERT_EQ(sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource +
               "/launch_scripts/pendulum_sweep.yaml --quick --seeds 3 --pipelines 3 --domain 47 --ready-timeout 120 --out " +
               (out / "run").string() + " > " + log + " 2>&1"),
            0)
      << slurp(log);
  const std::string text = slurp(log);
  for (const char* p : {"[seeds_p0]", "[seeds_p1]", "[seeds_p2]", "[recorder]"}) EXPECT_NE(text.find(p), std::string::npos) << p << "\n" << text;
  EXPECT_NE(text.find("mosaic launch: namespace 'sweep_"), std::string::npos) << text;
  EXPECT_NE(text.find("(this launch's own; --ns chooses one)"), std::string::npos) << text;
  EXPECT_EQ(slurp(out / "run" / "trials.csv"), slurp(out / "library" / "trials.csv")) << "the sweep differs from the library runner";
  EXPECT_EQ(count_processes("[m]osaic_container.*--launch " + kSource + "/launch_scripts/pendulum_sweep.yaml.*--domain 47 "), 0);
}

// The walker in per_pipeline processes: seeds_p0 .. seeds_p2 each run the
// walker plant and the generic reward, forward, rl and arbiter plug-ins on
// one seed; the walker recorder gathers the three into the library runner's
// trials.csv, trajectory.csv and modules.json, byte for byte.
TEST(Sweep, WalkerThreePipelineProcessesAndARecorderMatchTheLibraryRunner) {
  const fs::path out = temp("walker-three");
  ASSERT_EQ(sh(std::string(MOSAIC_WALKER_BIN) + " --config " + kSource + "/launch_scripts/walker.yaml --quick --seeds 3 --out " +
               (out / "library").string() + " > /dev/null"),
            0);
  const std::string log = (out / "launch.log").string();
  ASSERT_EQ(sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource +
               "/launch_scripts/walker_sweep.yaml --quick --seeds 3 --pipelines 3 --domain 35 --ns walker_sweep_t" +
               std::to_string(getpid()) + " --ready-timeout 120 --out " + (out / "run").string() + " > " + log + " 2>&1"),
            0)
      << slurp(log);
  const std::string text = slurp(log);
  for (const char* p : {"[seeds_p0]", "[seeds_p1]", "[seeds_p2]", "[recorder]"}) EXPECT_NE(text.find(p), std::string::npos) << p << "\n" << text;
  for (const char* f : {"trials.csv", "trajectory.csv", "modules.json"}) {
    const std::string expected = slurp(out / "library" / f);
    ASSERT_FALSE(expected.empty()) << f;
    EXPECT_EQ(slurp(out / "run" / f), expected) << f << " of the walker sweep differs from the library runner";
  }
  EXPECT_NE(slurp(out / "run" / "summary.json").find("\"deadline_misses\": 0"), std::string::npos) << slurp(out / "run" / "summary.json");
  EXPECT_EQ(count_processes("[m]osaic_container.*--launch " + kSource + "/launch_scripts/walker_sweep.yaml.*--domain 35 "), 0);
}

TEST(Sweep, PipelineSharesAreRefusedWhereTheyDoNotApply) {
  const fs::path out = temp("refused");
  const std::string container = MOSAIC_CONTAINER_BIN, log = (out / "log").string();
  // --pipeline for a process that is not per_pipeline.
  EXPECT_EQ(sh(container + " --launch " + kSource + "/launch_scripts/pendulum_sweep.yaml --process recorder --pipeline 0 > " + log + " 2>&1"), 2);
  EXPECT_NE(slurp(log).find("--pipeline 0: process 'recorder' is not per_pipeline"), std::string::npos) << slurp(log);
  // A share outside the run's pipelines (run.pipelines: 2).
  EXPECT_EQ(sh(container + " --launch " + kSource + "/launch_scripts/pendulum_sweep.yaml --process seeds --pipeline 2 > " + log + " 2>&1"), 2);
  EXPECT_NE(slurp(log).find("--pipeline: expected j or j-k within 0..1 (--pipelines 2), got '2'"), std::string::npos) << slurp(log);
  // Not a share at all.
  EXPECT_EQ(sh(container + " --launch " + kSource + "/launch_scripts/pendulum_sweep.yaml --process seeds --pipeline 1-0 > " + log + " 2>&1"), 2);
  EXPECT_NE(slurp(log).find("--pipeline: expected a pipeline j or a range j-k"), std::string::npos) << slurp(log);
  // The launcher assigns the shares itself.
  EXPECT_EQ(sh(std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_sweep.yaml --pipeline 0 > " + log + " 2>&1"), 2);
  EXPECT_NE(slurp(log).find("mosaic launch: --pipeline: the launcher starts one container per pipeline"), std::string::npos) << slurp(log);
  // One file for every host: none of the listed interfaces is this host's.
  EXPECT_EQ(sh(container + " --launch " + kSource + "/launch_scripts/pendulum_sweep_hosts.yaml --process seeds --pipeline 0 > " + log + " 2>&1"),
            2);
  EXPECT_NE(slurp(log).find("transport.interfaces: none of 10.201.0.1, 10.201.0.2, 10.201.0.3 is an address of this host"),
            std::string::npos)
      << slurp(log);
}
