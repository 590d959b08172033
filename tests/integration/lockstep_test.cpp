// Lock-step component runs give exactly the library runner's numbers:
// trials.csv is bit-identical between mosaic_pendulum, the single-process
// container, the distributed launch on Cyclone DDS, on Fast DDS, and the
// mixed-vendor launch (plant on Fast DDS, learners on Cyclone DDS). Killing
// the arbiter mid-run ends the run naming it, after the plant reports
// deadline misses; nothing is left running. QoS overrides from a launch file
// reach the wire; Fast DDS shared memory, pipelines on a multi-threaded
// executor and `mosaic run pendulum --study` (flat RL and MMRL as the agent
// component) all give the library runner's files; so do the walker components
// (one process, and two processes on each vendor). All on loopback, each test
// on its own domain id.
#include <gtest/gtest.h>

#include "../support/shell.hpp"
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

using mosaic::test::count_processes;
using mosaic::test::sh;
using mosaic::test::slurp;
fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-lockstep", name); }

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

/// A copy of a shipped launch file in `dir`, with `from` replaced by `to` and
/// its relative file names made absolute.
fs::path launch_variant(const fs::path& dir, const std::string& file, const std::string& from, const std::string& to) {
  std::string text = slurp(kSource + "/launch_scripts/" + file);
  for (const auto& [a, b] : {std::pair<std::string, std::string>{from, to},
                             {"parameters: pendulum.yaml", "parameters: " + kSource + "/launch_scripts/pendulum.yaml"},
                             {"qos: qos.yaml", "qos: " + kSource + "/launch_scripts/qos.yaml"}}) {
    const auto at = text.find(a);
    EXPECT_NE(at, std::string::npos) << a;
    if (at != std::string::npos) text.replace(at, a.size(), b);
  }
  const fs::path p = dir / ("variant-" + file);
  std::ofstream(p) << text;
  return p;
}

/// `mosaic launch FILE --quick --seeds 2 EXTRA` writes the library runner's
/// trials.csv; its log has `log_has` in it (when given) and not `log_lacks`.
void expect_identical_launch(const std::string& file, const std::string& extra, int domain, const std::string& log_has = "",
                             const std::string& log_lacks = "") {
  const fs::path out = temp("launch-" + std::to_string(domain));
  const std::string log = (out / "launch.log").string();
  const std::string path = fs::path(file).is_absolute() ? file : kSource + "/launch_scripts/" + file;
  // A namespace of this test process's own: another session running the same
  // test on the same shared machine (same domain) must not exchange samples
  // with this run (two runs in one namespace break each other, issue 14).
  const std::string ns = "pendulum_t" + std::to_string(getpid());
  const int rc = sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + path + " --quick --seeds 2 --domain " +
                    std::to_string(domain) + " --ns " + ns + " --out " + out.string() + " " + extra + " > " + log + " 2>&1");
  ASSERT_EQ(rc, 0) << slurp(log);
  const std::string trials = slurp(out / "trials.csv");
  ASSERT_FALSE(reference().empty());
  EXPECT_EQ(trials, reference()) << file << " " << extra << " differs from the library runner";
  EXPECT_NE(slurp(out / "summary.json").find("\"deadline_misses\": 0"), std::string::npos);
  if (!log_has.empty()) EXPECT_NE(slurp(log).find(log_has), std::string::npos) << slurp(log);
  if (!log_lacks.empty()) EXPECT_EQ(slurp(log).find(log_lacks), std::string::npos) << slurp(log);
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain)), 0);
}

// The container's ready line when it fuses a pipeline's four learners
// (framework/fused_step.hpp), and when their plant, in the same process, drives the step.
const std::string kFused = "learners fused in 1 step(s)";
const std::string kDriven = kFused + " driven by the plant";

}  // namespace

TEST(LockStep, SingleProcessContainerMatchesTheLibraryRunner) {
  // By default the four learners of the one process run as a fused step,
  // which the plant drives (its Action and RL responsibility in the frame).
  expect_identical_launch("pendulum_single_process.yaml", "", 41, kDriven);
}

TEST(LockStep, SingleProcessContainerWithItsPlantOnMessagesMatchesTheLibraryRunner) {
  // The four learners fused, the plant on the lock-step messages.
  expect_identical_launch("pendulum_single_process.yaml", "--learner-step learners", 99, kFused, kDriven);
}

TEST(LockStep, SingleProcessContainerOnMessagesMatchesTheLibraryRunner) {
  // The same components with every stage on its own topics, in one process.
  expect_identical_launch("pendulum_single_process.yaml", "--learner-step messages", 75, "", kFused);
}

TEST(LockStep, FusedLearnersWithTheirPlantInAnotherProcessMatchTheLibraryRunner) {
  // The learners' process fuses its four; the Action and the RL
  // responsibility go to the plant's process over DDS (Publisher::has_readers
  // sees a remote reader), the other topics stay in the step.
  const fs::path dir = temp("fused-remote-plant");
  const fs::path file = dir / "two_processes.yaml";
  mosaic::test::write_fused_learners_launch(file, kSource);
  expect_identical_launch(file.string(), "", 76, kFused, kDriven);
  expect_identical_launch(file.string(), "--dds fastdds", 86, kFused, kDriven);
}

TEST(LockStep, AReaderOutsideAFusedRunGetsEveryStepOfALearnersTopic) {
  // In a fused step the plant drives, the reward component builds its
  // Responsibility message and the arbiter the RL one only for a reader
  // (Publisher::has_readers; the plant reads lambda_c in the step's frame):
  // one in another process, here a probe started before the run, gets one
  // for every step.
  const std::string ns = "fusedwatch_t" + std::to_string(getpid()), domain = "88";
  const fs::path out = temp("fused-watch");
  const auto watch = [&](const char* topic, const char* name) {
    return "( timeout 120 " + std::string(MOSAIC_DDS_PROBE) + " watch --dds cyclonedds --domain " + domain + " --ns " + ns +
           " --topic " + topic + " --timeout 90 > " + (out / name).string() + " 2>&1 & )";
  };
  ASSERT_EQ(sh(watch("reward/responsibility", "reward.log")), 0);
  ASSERT_EQ(sh(watch("rl/responsibility", "rl.log")), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the probes' participants are up
  const std::string log = (out / "run.log").string();
  ASSERT_EQ(sh("timeout 120 " + std::string(MOSAIC_CONTAINER_BIN) + " --launch " + kSource +
               "/launch_scripts/pendulum_single_process.yaml --process all --quick --seeds 2 --domain " + domain + " --ns " + ns +
               " --out " + out.string() + " > " + log + " 2>&1"),
            0)
      << slurp(log);
  EXPECT_NE(slurp(log).find(kDriven), std::string::npos) << slurp(log);
  EXPECT_EQ(slurp(out / "trials.csv"), reference());
  const auto report = [&](const char* name) {
    for (int i = 0; i < 200 && slurp(out / name).find("watch:") == std::string::npos; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return slurp(out / name);
  };
  const std::string reward = report("reward.log"), rl = report("rl.log");
  unsigned long long rn = 0, rfirst = 0, rlast = 0, rgaps = 0, ln = 0, lfirst = 0, llast = 0, lgaps = 0;
  char layer[32] = {};
  ASSERT_EQ(std::sscanf(reward.c_str(), "watch: samples %llu steps %llu..%llu gaps %llu layer %31s", &rn, &rfirst, &rlast, &rgaps, layer), 5)
      << reward;
  ASSERT_EQ(std::sscanf(rl.c_str(), "watch: samples %llu steps %llu..%llu gaps %llu", &ln, &lfirst, &llast, &lgaps), 4) << rl;
  EXPECT_GT(rn, 0u) << reward;
  EXPECT_EQ(rgaps, 0u) << "every step from the first the reader got: " << reward;
  EXPECT_EQ(std::string(layer), "reward");
  EXPECT_EQ(lgaps, 0u) << rl;
  EXPECT_EQ(rlast, llast) << "to the run's last step: " << reward << rl;
  EXPECT_EQ(count_processes("[m]osaic_dds_probe watch.*--domain " + domain), 0);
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
  const std::string cmd = std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/tests/integration/pendulum_killed.yaml --domain 45 --ns killed_t" + std::to_string(getpid()) + " --seeds 1 --out " +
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
  EXPECT_NE(text.find("missed the 0.2 s deadline"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain 45"), 0);
}

TEST(LockStep, QosOverridesFromTheLaunchFileReachTheWire) {
  // The shipped distributed launch file with one ROS 2-shaped override: the
  // plant's state publisher best effort. Every learner's reliable reader must
  // then report the incompatibility naming topic and policy, and the plant
  // must refuse to start, naming the readers it lacks.
  const fs::path out = temp("qos");
  const fs::path file = launch_variant(out, "pendulum_distributed.yaml", "  transport: loopback",
                                       "  transport: loopback\n  qos_overrides:\n    /pendulum/state:\n      publisher: {reliability: best_effort}");
  const std::string log = (out / "launch.log").string();
  // In a namespace of this process's own: the override, keyed by the launch
  // file's namespace (/pendulum/state), applies to the same topic there.
  const std::string ns = "qos_t" + std::to_string(getpid());
  const int rc = sh("timeout 60 " + std::string(MOSAIC_LAUNCH_BIN) + " " + file.string() +
                    " --quick --seeds 1 --domain 46 --ns " + ns + " --ready-timeout 4 --out " + out.string() + " > " + log + " 2>&1");
  const std::string got = slurp(log);
  EXPECT_NE(rc, 0) << got;
  EXPECT_NE(got.find("incompatible QoS on rt/" + ns + "/state: RELIABILITY"), std::string::npos) << got;
  EXPECT_NE(got.find("not every reader matched within 4 s: plant: rt/" + ns + "/state"), std::string::npos) << got;
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain 46"), 0);
}

TEST(LockStep, ObserversHoldStepZeroUntilTheyHaveMatched) {
  // --observers 1 with nobody watching: the plant's trial summaries have only
  // the recorder, so the run must not start, and the ready timeout names the
  // topic and the count it waited for.
  const fs::path out = temp("observers");
  const std::string log = (out / "launch.log").string();
  const std::string ns = "observers_t" + std::to_string(getpid());
  const int rc = sh("timeout 60 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_single_process.yaml" +
                    " --quick --seeds 1 --domain 46 --ns " + ns + " --observers 1 --ready-timeout 3 --out " + out.string() + " > " + log + " 2>&1");
  const std::string got = slurp(log);
  EXPECT_NE(rc, 0) << got;
  EXPECT_NE(got.find("rt/" + ns + "/trial_summary (1 of 2 readers)"), std::string::npos) << got;
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain 46"), 0);
}

TEST(LockStep, DistributedOnFastDdsWithSharedMemoryMatchesTheLibraryRunner) {
  // transport from the launch YAML: the loopback profile plus Fast DDS's
  // shared-memory transport.
  const fs::path dir = temp("shm");
  const fs::path file = launch_variant(dir, "pendulum_distributed.yaml", "  transport: loopback",
                                       "  transport: {profile: loopback, shared_memory: true}");
  expect_identical_launch(file.string(), "--dds fastdds", 47);
}

namespace {

/// The library runner's four files for `args`, and the same through `cmd`.
void expect_same_files(const fs::path& a, const fs::path& b) {
  for (const char* f : {"trials.csv", "blocks.csv", "modules.json"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f << ": " << a << " against " << b;
  }
}

}  // namespace

TEST(LockStep, PipelinesOnAMultiThreadedExecutorMatchTheLibraryRunner) {
  // Three seeds over two pipelines (2 + 1) on two executor lanes.
  const fs::path out = temp("pipelines"), ref = temp("pipelines-ref");
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 3 --out " +
               ref.string() + " > /dev/null"), 0);
  const std::string log = (out / "run.log").string();
  ASSERT_EQ(sh("timeout 120 " + std::string(MOSAIC_CONTAINER_BIN) + " --launch " + kSource +
               "/launch_scripts/pendulum_single_process.yaml --process all --quick --seeds 3 --pipelines 2 --executor multi "
               "--threads 2 --domain 48 --ns pipelines_t" + std::to_string(getpid()) + " --out " + out.string() + " > " + log + " 2>&1"), 0) << slurp(log);
  expect_same_files(ref, out);
}

TEST(LockStep, MosaicRunPendulumStudyThroughTheContainerMatchesTheLibraryRunner) {
  // The main command: MOSAIC-MR as its four components, flat RL and MMRL as
  // the agent component, tau 1 and 0.5; every file of all four runs.
  const fs::path out = temp("study"), ref = temp("study-ref");
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --study --quick --seeds 2 --out " +
               ref.string() + " > /dev/null"), 0);
  const std::string log = (out / "run.log").string();
  ASSERT_EQ(sh("timeout 300 env MOSAIC_BUILD_DIR=" + std::string(MOSAIC_BUILD_DIR) + " " + kSource +
               "/launch_scripts/mosaic run pendulum --study --quick --seeds 2 --out " + out.string() + " > " + log + " 2>&1"), 0)
      << slurp(log);
  for (const char* run : {"mosaic-mr-tau1", "flat-tau1", "mmrl-tau1", "mosaic-mr-tau0.5"}) expect_same_files(ref / run, out / run);
  EXPECT_NE(slurp(log).find("flat tau=1 as components in one mosaic_container"), std::string::npos) << slurp(log);
  EXPECT_EQ(count_processes("[m]osaic_container.*mosaic_run_"), 0);
}

// The walker of Section 4 as components: the walker plant (which publishes
// each trial with its strides), the walker recorder (which writes the run's
// files) and the generic learners or the walker agent, in one process, in
// four on each vendor and on both, and in two pipelines on a multi-threaded
// executor, give the library runner's trials.csv, trajectory.csv and
// modules.json byte for byte. In one process the walker plant drives the
// fused learners' step by default (lambda_c, lambda_r and lambda_f in the
// step's frame), or stays on the messages (--learner-step learners).
TEST(LockStep, WalkerComponentsMatchTheLibraryRunner) {
  const fs::path ref = temp("walker-reference");
  ASSERT_EQ(sh(std::string(MOSAIC_WALKER_BIN) + " --config " + kSource + "/launch_scripts/walker.yaml --quick --seeds 2 --out " +
               ref.string() + " > /dev/null"),
            0);
  // summary.json's start counts: from "start_draws" to the trial starts' fractions.
  const auto start_counts = [](const std::string& summary) {
    const size_t from = summary.find("\"start_draws\""), to = summary.find("\"reward_rate\"");
    return from == std::string::npos || to == std::string::npos || to < from ? std::string("(none)") : summary.substr(from, to - from);
  };
  struct Case {
    const char* file;
    const char* extra;
    int domain;
    std::string log_has = "", log_lacks = "";  // the container's ready line says how the step ran
  };
  // The generic reward, forward, rl and arbiter components in one process, in
  // four on each vendor and on both; the whole learner as one component; and
  // the two seeds over two pipelines (1 + 1) on two executor lanes.
  ASSERT_NE(start_counts(slurp(ref / "summary.json")), "(none)");
  for (const Case& c : {Case{"walker_single_process.yaml", "", 51, kDriven}, Case{"walker_distributed.yaml", "", 52},
                        Case{"walker_distributed.yaml", "--dds fastdds", 53}, Case{"walker_mixed_vendor.yaml", "", 54},
                        Case{"walker_agent.yaml", "", 55}, Case{"walker_single_process.yaml", "--learner-step messages", 77},
                        Case{"walker_single_process.yaml", "--learner-step learners", 57, kFused, kDriven},
                        Case{"walker_single_process.yaml", "--pipelines 2 --executor multi --threads 2", 56,
                             "learners fused in 2 step(s) driven by the plant"}}) {
    const fs::path out = temp("walker-" + std::to_string(c.domain));
    const std::string log = (out / "launch.log").string();
    ASSERT_EQ(sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/" + c.file +
                 " --quick --seeds 2 --domain " + std::to_string(c.domain) + " --ns walker_t" + std::to_string(getpid()) +
                 " --out " + out.string() + " " + c.extra + " > " +
                 log + " 2>&1"),
              0)
        << slurp(log);
    for (const char* f : {"trials.csv", "trajectory.csv", "modules.json"}) {
      const std::string expected = slurp(ref / f);
      ASSERT_FALSE(expected.empty()) << f;
      EXPECT_EQ(slurp(out / f), expected) << c.file << " " << c.extra << ": " << f << " differs from the library runner";
    }
    EXPECT_NE(slurp(out / "summary.json").find("\"deadline_misses\": 0"), std::string::npos);
    // The recorder counts the starts the plant drew (walker_run_starts: in one process, the plant's own).
    EXPECT_EQ(start_counts(slurp(out / "summary.json")), start_counts(slurp(ref / "summary.json"))) << c.file << " " << c.extra;
    if (!c.log_has.empty()) EXPECT_NE(slurp(log).find(c.log_has), std::string::npos) << c.file << " " << c.extra << ": " << slurp(log);
    if (!c.log_lacks.empty()) EXPECT_EQ(slurp(log).find(c.log_lacks), std::string::npos) << c.file << " " << c.extra << ": " << slurp(log);
    EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(c.domain)), 0);
  }
}

TEST(Container, FindsPlugInsByNameThroughTheManifestAndLoadsNothingElse) {
  // A library in MOSAIC_COMPONENT_PATH that no manifest lists is never
  // loaded (the old rule loaded every libmosaic_component_*.so in a folder,
  // so a stale or broken one stopped every run); an unknown plug-in's error
  // lists the known ones and the manifests read; a bad manifest line is named.
  const fs::path dir = temp("manifest");
  std::ofstream(dir / "libmosaic_component_stale.so") << "not a library";
  const std::string log = (dir / "log").string();
  const std::string env = "MOSAIC_COMPONENT_PATH=" + dir.string() + " ";
  EXPECT_EQ(sh(env + MOSAIC_CONTAINER_BIN + " --component mosaic::NoSuchPlugin > " + log + " 2>&1"), 2);
  std::string text = slurp(log);
  EXPECT_EQ(text.find("stale"), std::string::npos) << text;
  EXPECT_NE(text.find("unknown plug-in 'mosaic::NoSuchPlugin'"), std::string::npos) << text;
  EXPECT_NE(text.find("mosaic::RewardModules"), std::string::npos) << text;
  EXPECT_NE(text.find("mosaic_components.manifest"), std::string::npos) << text;
  std::ofstream(dir / "mosaic_components.manifest") << "# a user's plug-ins\ncomponent mosaic::Broken\n";
  EXPECT_EQ(sh(env + MOSAIC_CONTAINER_BIN + " --component mosaic::Broken > " + log + " 2>&1"), 2);
  text = slurp(log);
  EXPECT_NE(text.find((dir / "mosaic_components.manifest").string() + ":2: expected 'component|task NAME LIBRARY'"),
            std::string::npos)
      << text;
}

TEST(Launcher, RefusesABadRunOptionOnceBeforeStartingAnyProcess) {
  // --seeds 0 and -1 used to run the experiment file's 10 seeds, 100000000
  // ended in bad_alloc, --tau inf was accepted, --domain 500 was not checked,
  // and the error came once per container.
  const fs::path dir = temp("options");
  const std::string log = (dir / "log").string();
  const std::string ns = "launcher_t" + std::to_string(::getpid());  // this test's processes alone
  struct Case {
    const char* option;
    const char* message;
  };
  for (const Case& c : {Case{"--seeds 0", "--seeds: must lie in [1, 10000], got 0"},
                        Case{"--seeds -1", "--seeds: must lie in [1, 10000], got -1"},
                        Case{"--seeds 100000000", "--seeds: must lie in [1, 10000], got 100000000"},
                        Case{"--tau inf", "--tau: must be > 0 and at most 10000 [s], got inf"},
                        Case{"--domain 500", "--domain: must lie in [0, 232], got 500"},
                        Case{"--first-seed x", "--first-seed: expected a whole number, got 'x'"},
                        Case{"--config /tmp", "--config: /tmp is not a readable file"},
                        Case{"--out /proc/x", "--out: cannot write into /proc/x (No such file or directory)"}}) {
    EXPECT_EQ(sh(std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_distributed.yaml --quick --ns " + ns + " " +
                 c.option + " > " + log + " 2>&1"),
              2)
        << c.option;
    const std::string text = slurp(log);
    EXPECT_EQ(text, std::string("mosaic launch: ") + c.message + "\n") << c.option;
  }
  EXPECT_EQ(count_processes("[m]osaic_container.*" + ns), 0);
}
