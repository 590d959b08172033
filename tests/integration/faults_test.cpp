// Faults a distributed run must survive or end cleanly from (issue 14,
// "Supervision"; README "Faults"):
// - a learner process stopped (kill -STOP) for longer than its DDS lease
//   (Cyclone DDS: 10 s) and then continued: the samples sent to and from it
//   while its lease had expired are gone, the plant publishes the state of the
//   stalled step again after each missed deadline, the learners answer with
//   what they published for that step, and the run ends with the library
//   runner's bytes and the misses counted;
// - a learner that stays frozen: after deadline_misses_to_fail misses in a row
//   the plant ends the run naming the inputs it lacks, and the launcher stops
//   every process (including the frozen one);
// - a launcher killed with -9: its containers end with it (PR_SET_PDEATHSIG).
// All on loopback, each test on its own domain and namespace.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/shell.hpp"

namespace fs = std::filesystem;

namespace {

using mosaic::test::count_processes;
using mosaic::test::sh;
using mosaic::test::slurp;
fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-faults", name); }

const std::string kSource = MOSAIC_SOURCE_DIR;

/// pendulum_distributed.yaml with the plant's deadline parameters set and its file names absolute.
fs::path variant(const fs::path& dir, const std::string& plant_parameters) {
  std::string text = slurp(kSource + "/launch_scripts/pendulum_distributed.yaml");
  for (const auto& [a, b] : {std::pair<std::string, std::string>{"{plugin: mosaic::PendulumPlant, name: plant}",
                                                                 "{plugin: mosaic::PendulumPlant, name: plant, ros__parameters: " +
                                                                     plant_parameters + "}"},
                             {"parameters: pendulum.yaml", "parameters: " + kSource + "/launch_scripts/pendulum.yaml"},
                             {"qos: qos.yaml", "qos: " + kSource + "/launch_scripts/qos.yaml"}}) {
    const auto at = text.find(a);
    EXPECT_NE(at, std::string::npos) << a;
    if (at != std::string::npos) text.replace(at, a.size(), b);
  }
  const fs::path p = dir / "faults.yaml";
  std::ofstream(p) << text;
  return p;
}

std::string ns() { return "faults_t" + std::to_string(getpid()); }

/// Waits until every one of the launch's `processes` processes (four by default) has said it is ready.
bool wait_ready(const std::string& log, std::chrono::seconds limit, size_t processes = 4) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    const std::string text = slurp(log);
    size_t n = 0;
    for (size_t at = text.find("component(s) ready"); at != std::string::npos; at = text.find("component(s) ready", at + 1)) ++n;
    if (n == processes) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Waits until `component` has written a checkpoint file in run/checkpoints.
bool wait_checkpoint(const fs::path& run, const std::string& component, std::chrono::seconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run / "checkpoints", ec))
      if (e.path().filename().string().rfind(component + "_seed", 0) == 0 && e.path().extension() == ".ckpt") return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// The pid of the container running `process` on `domain`, or 0.
int container_pid(const std::string& process, int domain) {
  FILE* f = ::popen(("pgrep -f -- '[m]osaic_container.*--process " + process + " .*--domain " + std::to_string(domain) + " '").c_str(), "r");
  int pid = 0;
  if (f) {
    if (std::fscanf(f, "%d", &pid) != 1) pid = 0;
    ::pclose(f);
  }
  return pid;
}

/// Ends whatever a failed test left behind on `domain` (stopped processes too).
void clean_up(int domain) {
  sh("pkill -CONT -f -- '[m]osaic_container.*--domain " + std::to_string(domain) + " '");
  sh("pkill -KILL -f -- '[m]osaic_(container|launch).*--domain " + std::to_string(domain) + " '");
}

/// Runs the launch file `file` (--quick --seeds 2 on Cyclone DDS) and, once
/// its `processes` containers are ready (their log holding `ready_has`),
/// stops the container of process `stopped` for 12 s: longer than Cyclone's
/// participant lease (10 s), so the others drop its participant and what was
/// sent to it meanwhile. The plant resends State, the stopped side answers
/// again: the run ends with the library runner's trials.csv and its
/// deadline misses counted, and leaves no process behind.
void expect_recovery_from_a_stop_past_the_lease(const fs::path& file, const std::string& stopped, size_t processes, int domain,
                                                const fs::path& out, const std::string& ready_has = "") {
  const std::string log = (out / "launch.log").string();
  const fs::path ref = out / "library";
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 2 --out " +
               ref.string() + " > /dev/null"),
            0);
  int rc = -1;
  std::thread launcher([&] {
    rc = sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + file.string() + " --quick --seeds 2 --dds cyclonedds --domain " +
            std::to_string(domain) + " --ns " + ns() + " --out " + (out / "run").string() + " > " + log + " 2>&1");
  });
  ASSERT_TRUE(wait_ready(log, std::chrono::seconds(60), processes)) << slurp(log);
  ASSERT_NE(slurp(log).find(ready_has), std::string::npos) << slurp(log);
  const int pid = container_pid(stopped, domain);
  ASSERT_GT(pid, 0) << slurp(log);
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  std::this_thread::sleep_for(std::chrono::seconds(12));
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
  launcher.join();
  const std::string text = slurp(log);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("publishing State("), std::string::npos) << text;
  EXPECT_EQ(slurp(out / "run" / "trials.csv"), slurp(ref / "trials.csv")) << "the recovered run differs from the library runner";
  const std::string summary = slurp(out / "run" / "summary.json");
  EXPECT_NE(summary.find("\"deadline_misses\""), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"deadline_misses\": 0"), std::string::npos) << "the stall was not counted: " << summary;
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

}  // namespace

TEST(Faults, ALearnerStoppedPastItsLeaseRejoinsAndTheBytesDoNotChange) {
  const fs::path out = temp("stopped");
  expect_recovery_from_a_stop_past_the_lease(variant(out, "{action_deadline: 1.0, deadline_misses_to_fail: 60}"), "rl", 4, 81, out);
}

TEST(Faults, FusedLearnersStoppedPastTheirLeaseRecoverAndTheBytesDoNotChange) {
  // The four learners in one process run as a fused step
  // (framework/fused_step.hpp), the plant and recorder in another. Stopped
  // past Cyclone's lease, the learners' process loses the plant's readers
  // and what it sent meanwhile; the plant's resend of State(k) must still get
  // Action(k) and the RL responsibility replayed, as on the message path.
  const fs::path out = temp("fused-stopped");
  const fs::path file = out / "fused.yaml";
  mosaic::test::write_fused_learners_launch(file, kSource, "{action_deadline: 1.0, deadline_misses_to_fail: 60}");
  expect_recovery_from_a_stop_past_the_lease(file, "learners", 2, 89, out, "learners fused in 1 step(s)");
}

TEST(Faults, AFrozenLearnerEndsTheRunAfterKMissedDeadlinesInARow) {
  const int domain = 82;
  const fs::path out = temp("frozen");
  const std::string log = (out / "launch.log").string();
  const fs::path file = variant(out, "{action_deadline: 0.2, deadline_misses_to_fail: 5}");
  int rc = -1;
  std::thread launcher([&] {
    rc = sh("timeout 120 " + std::string(MOSAIC_LAUNCH_BIN) + " " + file.string() + " --quick --seeds 2 --domain " +
            std::to_string(domain) + " --ns " + ns() + " --out " + (out / "run").string() + " > " + log + " 2>&1");
  });
  ASSERT_TRUE(wait_ready(log, std::chrono::seconds(60))) << slurp(log);
  const int rl = container_pid("rl", domain);
  ASSERT_GT(rl, 0);
  ASSERT_EQ(::kill(rl, SIGSTOP), 0);  // never continued: the launcher must end it
  launcher.join();
  const std::string text = slurp(log);
  EXPECT_EQ(rc, 1) << text;
  EXPECT_NE(text.find("(5 in a row of at most 5"), std::string::npos) << text;
  EXPECT_NE(text.find("; ending the run (their publishers are gone or frozen)"), std::string::npos) << text;
  EXPECT_NE(text.find("process 'plant' exited with status 1"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out / "run" / "trials.csv"));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

TEST(Faults, ContainersEndWhenTheirLauncherIsKilled) {
  const int domain = 83;
  const fs::path out = temp("orphans");
  const std::string log = (out / "launch.log").string();
  const std::string cmd = std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_distributed.yaml --seeds 1 --domain " +
                          std::to_string(domain) + " --ns " + ns() + " --out " + (out / "run").string();
  std::thread launcher([&] { sh(cmd + " > " + log + " 2>&1"); });
  ASSERT_TRUE(wait_ready(log, std::chrono::seconds(60))) << slurp(log);
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 4);
  EXPECT_EQ(sh("pkill -KILL -f -- '[m]osaic_launch .*--domain " + std::to_string(domain) + " '"), 0);
  launcher.join();
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " ") > 0 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0) << "orphaned containers";
  clean_up(domain);
}

// Containers started by hand (another host's share of a run, no launcher to
// stop them): when the plant's process dies, the learners and the recorder
// see its writers unmatched (Cyclone: at its 10 s lease) and end after
// --peer-timeout, status 1, naming the topic, instead of waiting forever.
TEST(Faults, HandStartedContainersEndWhenThePlantIsGone) {
  const int domain = 87;
  const fs::path out = temp("plant_gone");
  std::vector<std::thread> procs;
  std::vector<int> status(4, -1);
  const std::vector<std::string> names = {"plant", "models", "rl", "arbiter"};
  for (size_t i = 0; i < names.size(); ++i)
    procs.emplace_back([&, i] {
      status[i] = sh(std::string(MOSAIC_CONTAINER_BIN) + " --launch " + kSource + "/launch_scripts/pendulum_distributed.yaml --process " +
                     names[i] + " --seeds 1 --domain " + std::to_string(domain) + " --ns " + ns() + " --peer-timeout 3 --out " +
                     (out / "run").string() + " > " + (out / (names[i] + ".log")).string() + " 2>&1");
    });
  const auto ready = [&] {
    size_t n = 0;
    for (const auto& p : names) n += slurp(out / (p + ".log")).find("component(s) ready") != std::string::npos;
    return n == names.size();
  };
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!ready() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(ready());
  std::this_thread::sleep_for(std::chrono::seconds(1));  // some steps into the run (a full seed takes minutes)
  EXPECT_EQ(sh("pkill -KILL -f -- '[m]osaic_container.*--process plant .*--domain " + std::to_string(domain) + " '"), 0);
  // The lease (10 s) plus --peer-timeout (3 s) plus the start above; the
  // guard kills what is left so the test never hangs.
  std::thread guard([&] {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " ") > 0 && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    clean_up(domain);
  });
  for (auto& t : procs) t.join();
  guard.join();
  for (size_t i = 1; i < names.size(); ++i) {
    EXPECT_EQ(status[i], 1) << names[i] << ": " << slurp(out / (names[i] + ".log"));
    EXPECT_NE(slurp(out / (names[i] + ".log")).find("its peers have been gone for 3 s"), std::string::npos) << names[i];
  }
  EXPECT_NE(slurp(out / "rl.log").find("state (0 of 1 writers)"), std::string::npos) << slurp(out / "rl.log");
}

TEST(Isolation, ASecondRunInTheSameNamespaceIsRefusedAndTheFirstIsUnharmed) {
  const int domain = 84;
  const fs::path out = temp("second");
  const std::string log_a = (out / "a.log").string(), log_b = (out / "b.log").string();
  const fs::path ref = out / "library";
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 2 --out " +
               ref.string() + " > /dev/null"),
            0);
  const std::string launch = std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_distributed.yaml --quick --seeds 2 --domain " +
                             std::to_string(domain) + " --ns " + ns();
  int rc_a = -1;
  std::thread first([&] { rc_a = sh("timeout 150 " + launch + " --out " + (out / "a").string() + " > " + log_a + " 2>&1"); });
  ASSERT_TRUE(wait_ready(log_a, std::chrono::seconds(60))) << slurp(log_a);
  const int rc_b = sh("timeout 100 " + launch + " --out " + (out / "b").string() + " > " + log_b + " 2>&1");
  first.join();
  const std::string b = slurp(log_b);
  EXPECT_EQ(rc_b, 1) << b;
  EXPECT_NE(b.find("another run is using namespace '" + ns() + "' on domain " + std::to_string(domain) + ": process '"), std::string::npos) << b;
  EXPECT_FALSE(fs::exists(out / "b" / "trials.csv"));
  ASSERT_EQ(rc_a, 0) << slurp(log_a);
  EXPECT_EQ(slurp(out / "a" / "trials.csv"), slurp(ref / "trials.csv")) << "the first run was changed by the second";
  EXPECT_NE(slurp(out / "a" / "summary.json").find("\"deadline_misses\": 0"), std::string::npos);
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

TEST(Isolation, TwentyRunsAtOnceOnOneDomainDoNotMeet) {
  // Twenty single-process launches started together on one domain, ten on
  // each vendor, each in the namespace of its own that a launch takes by default:
  // every one ends with status 0, the library runner's trials and no sample
  // from another run (none dropped). Twenty is Cyclone's share of the
  // loopback participant indices with room to spare, and ten Fast DDS
  // participants of its fifteen (README "Faults").
  const int domain = 98, runs = 20;
  const fs::path out = temp("twenty");
  const fs::path ref = out / "library";
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 1 --out " +
               ref.string() + " > /dev/null"),
            0);
  // Each run's status into a file of its own, then wait for all of them.
  std::string script;
  for (int i = 0; i < runs; ++i) {
    const std::string n = std::to_string(i);
    script += "( timeout 120 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_single_process.yaml --dds " +
              (i % 2 ? "fastdds" : "cyclonedds") + " --quick --seeds 1 --domain " + std::to_string(domain) + " --out " +
              (out / ("run" + n)).string() + " > " + (out / ("run" + n + ".log")).string() + " 2>&1; echo $? > " +
              (out / ("run" + n + ".rc")).string() + " ) & ";
  }
  ASSERT_EQ(sh(script + "wait"), 0);
  const std::string expected = slurp(ref / "trials.csv");
  for (int i = 0; i < runs; ++i) {
    const std::string n = std::to_string(i);
    const std::string log = slurp(out / ("run" + n + ".log"));
    EXPECT_EQ(slurp(out / ("run" + n + ".rc")), "0\n") << "run " << n << ": " << log;
    EXPECT_EQ(slurp(out / ("run" + n) / "trials.csv"), expected) << "run " << n << ": " << log;
    EXPECT_NE(slurp(out / ("run" + n) / "summary.json").find("\"deadline_misses\": 0"), std::string::npos) << "run " << n;
    EXPECT_EQ(log.find("dropped"), std::string::npos) << "run " << n << " received another run's samples: " << log;
  }
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

TEST(Isolation, AStrangerAnsweringEveryStateEndsTheRunInsteadOfChangingIt) {
  // The stranger copies the run id from the State it reads, so only the
  // second, different answer for a step gives it away (AnswerCheck).
  const int domain = 85;
  const fs::path out = temp("stranger");
  const std::string log = (out / "launch.log").string();
  int rc = -1;
  std::thread launcher([&] {
    rc = sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource + "/launch_scripts/pendulum_distributed.yaml --quick --seeds 2 --domain " +
            std::to_string(domain) + " --ns " + ns() + " --out " + (out / "run").string() + " > " + log + " 2>&1");
  });
  const std::string probe = std::string(MOSAIC_DDS_PROBE) + " intrude --dds cyclonedds --timeout 40 --domain " +
                            std::to_string(domain) + " --ns " + ns() + " > " + (out / "stranger.log").string() + " 2>&1";
  std::thread stranger([&] { sh(probe); });
  launcher.join();
  const std::string text = slurp(log);
  EXPECT_EQ(rc, 1) << text;
  EXPECT_NE(text.find("with this run's id: a participant outside the run publishes on its action topic; ending the run"), std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(out / "run" / "trials.csv"));
  sh("pkill -f -- '[m]osaic_dds_probe intrude .*--domain " + std::to_string(domain) + " '");
  stranger.join();
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

namespace {

/// kill -9 of the rl container of `launch` (a distributed launch file of
/// launch_scripts/, with `restart: on-failure` added to its rl process and
/// `parameters:` set to `config`) once it has written a checkpoint: the
/// launcher stops the others, waits its back-off (1 s) and starts the whole
/// run again with --resume OUT; `files` equal the library runner's in `ref`.
void kill_rl_of_a_restartable_run(const std::string& launch, const std::string& parameters, const std::string& config,
                                  int domain, const fs::path& out, const fs::path& ref, const std::vector<std::string>& files) {
  const std::string log = (out / "launch.log").string();
  std::string text = slurp(kSource + "/launch_scripts/" + launch);
  for (const auto& [a, b] : {std::pair<std::string, std::string>{"  - name: rl\n", "  - name: rl\n    restart: on-failure\n"},
                             {"parameters: " + parameters, "parameters: " + config},
                             {"qos: qos.yaml", "qos: " + kSource + "/launch_scripts/qos.yaml"}}) {
    const auto at = text.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    text.replace(at, a.size(), b);
  }
  const fs::path file = out / "restart.yaml";
  std::ofstream(file) << text;
  const fs::path run = out / "run";
  int rc = -1;
  std::thread launcher([&] {
    rc = sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + file.string() + " --quick --seeds 2 --checkpoint-every 1 --domain " +
            std::to_string(domain) + " --ns " + ns() + " --out " + run.string() + " > " + log + " 2>&1");
  });
  const bool ready = wait_ready(log, std::chrono::seconds(60));
  const bool checkpointed = ready && wait_checkpoint(run, "rl", std::chrono::seconds(60));
  const int rl = container_pid("rl", domain);
  if (rl > 0) ::kill(rl, SIGKILL);
  launcher.join();
  const std::string got = slurp(log);
  ASSERT_TRUE(ready && checkpointed) << got;
  ASSERT_GT(rl, 0) << got;
  ASSERT_EQ(rc, 0) << got;
  EXPECT_NE(got.find("process 'rl' was killed by signal 9; stopping the run"), std::string::npos) << got;
  EXPECT_NE(got.find("restarting the run in 1 s from its last checkpoint in " + run.string() + " (restart 1 of at most 3)"),
            std::string::npos)
      << got;
  for (const auto& f : files) {
    EXPECT_FALSE(slurp(ref / f).empty()) << f;
    EXPECT_EQ(slurp(run / f), slurp(ref / f)) << f << ": the restarted run differs from the library runner";
  }
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

/// pendulum_distributed.yaml with `restart: rejoin` on process `process`
/// and the plant's action_deadline at 1 s: once `component` has written a
/// checkpoint, `process`'s container is killed with -9 (inside a block, so
/// its journal holds the steps since). The launcher starts that process alone
/// again (--rejoin): its components load their own latest checkpoints, replay
/// their journals, and the plant, which held State meanwhile, goes on. The
/// plant and the other processes are never restarted, and trials.csv equals
/// the library runner's byte for byte.
void kill_a_rejoining_process(const std::string& process, const std::string& component, const std::string& vendor, int domain) {
  const fs::path out = temp("rejoin-" + process), ref = out / "library", run = out / "run";
  const std::string log = (out / "launch.log").string();
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 2 --out " +
               ref.string() + " > /dev/null"),
            0);
  fs::path file = variant(out, "{action_deadline: 1.0}");
  std::string text = slurp(file.string());
  const std::string name = "  - name: " + process + "\n";
  const auto at = text.find(name);
  ASSERT_NE(at, std::string::npos) << name;
  text.insert(at + name.size(), "    restart: rejoin\n");
  std::ofstream(file) << text;
  int rc = -1;
  std::thread launcher([&] {
    rc = sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + file.string() + " --quick --seeds 2 --checkpoint-every 1 --dds " + vendor +
            " --domain " + std::to_string(domain) + " --ns " + ns() + " --out " + run.string() + " > " + log + " 2>&1");
  });
  const bool ready = wait_ready(log, std::chrono::seconds(60));
  const bool checkpointed = ready && wait_checkpoint(run, component, std::chrono::seconds(60));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // into the next block: the journal has steps to replay
  const int pid = container_pid(process, domain);
  if (pid > 0) ::kill(pid, SIGKILL);
  launcher.join();
  const std::string got = slurp(log);
  ASSERT_TRUE(ready && checkpointed) << got;
  ASSERT_GT(pid, 0) << got;
  ASSERT_EQ(rc, 0) << got;
  EXPECT_NE(got.find("process '" + process + "' was killed by signal 9; restarting it alone in 1 s to rejoin the run (restart 1 of at most 3)"),
            std::string::npos)
      << got;
  EXPECT_NE(got.find("[" + process + "] " + component + ": rejoins the run from its checkpoint after seed "), std::string::npos) << got;
  EXPECT_EQ(got.find("stopping the run"), std::string::npos) << got;
  // Every other process was started once: four "ready" lines, and one more from the rejoined one.
  size_t ready_lines = 0;
  for (size_t p = got.find("component(s) ready"); p != std::string::npos; p = got.find("component(s) ready", p + 1)) ++ready_lines;
  EXPECT_EQ(ready_lines, 5u) << got;
  EXPECT_EQ(slurp(run / "trials.csv"), slurp(ref / "trials.csv")) << "the run with a rejoined " << process << " differs from the library runner";
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

}  // namespace

// restart: rejoin (framework/journal.hpp): one learner process restarted in
// place while the run waits for it, for each learner process of the
// shipped layout: rl; reward + forward; arbiter + recorder (the recorder's
// journal is its trial log). Both vendors.
TEST(Faults, AKilledRlProcessWithRestartRejoinRejoinsAloneAndTheBytesDoNotChange) {
  kill_a_rejoining_process("rl", "rl", "cyclonedds", 69);
}
TEST(Faults, AKilledModelsProcessWithRestartRejoinRejoinsAloneAndTheBytesDoNotChange) {
  kill_a_rejoining_process("models", "forward", "fastdds", 70);
}
TEST(Faults, AKilledArbiterAndRecorderProcessWithRestartRejoinRejoinsAloneAndTheBytesDoNotChange) {
  kill_a_rejoining_process("arbiter", "recorder", "fastdds", 72);
}

TEST(Faults, APlantCannotHaveRestartRejoin) {
  const int domain = 71;
  const fs::path out = temp("rejoin-plant");
  fs::path file = variant(out, "{action_deadline: 1.0}");
  std::string text = slurp(file.string());
  const auto at = text.find("  - name: plant\n");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 16, "    restart: rejoin\n");
  std::ofstream(file) << text;
  const std::string log = (out / "launch.log").string();
  const int rc = sh("timeout 60 " + std::string(MOSAIC_LAUNCH_BIN) + " " + file.string() + " --quick --seeds 1 --domain " +
                    std::to_string(domain) + " --ns " + ns() + " --out " + (out / "run").string() + " > " + log + " 2>&1");
  const std::string got = slurp(log);
  EXPECT_NE(rc, 0) << got;
  EXPECT_NE(got.find("component 'plant' (mosaic::PendulumPlant) cannot rejoin a running run, so its process 'plant' cannot have restart: rejoin"),
            std::string::npos)
      << got;
  EXPECT_EQ(got.find("restarting it alone"), std::string::npos) << "bad input is not restarted: " << got;
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain) + " "), 0);
  clean_up(domain);
}

TEST(Faults, AProcessWithRestartOnFailureRestartsTheRunFromItsLastCheckpoint) {
  const fs::path out = temp("restart"), ref = out / "library";
  const std::string config = kSource + "/launch_scripts/pendulum.yaml";
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + config + " --quick --seeds 2 --out " + ref.string() + " > /dev/null"), 0);
  kill_rl_of_a_restartable_run("pendulum_distributed.yaml", "pendulum.yaml", config, 79, out, ref, {"trials.csv"});
}

// The walker's run (30 trials a seed, so the kill lands inside it) restarts
// from the walker components' checkpoints the same way.
TEST(Faults, AWalkerProcessWithRestartOnFailureRestartsTheRunFromItsLastCheckpoint) {
  const fs::path out = temp("walker-restart"), ref = out / "library";
  std::string text = slurp(kSource + "/launch_scripts/walker.yaml");
  const auto at = text.find("\ntrials: 10 ");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "\ntrials: 30 ");
  const fs::path config = out / "walker.yaml";
  std::ofstream(config) << text;
  ASSERT_EQ(sh(std::string(MOSAIC_WALKER_BIN) + " --config " + config.string() + " --quick --seeds 2 --out " + ref.string() + " > /dev/null"), 0);
  kill_rl_of_a_restartable_run("walker_distributed.yaml", "walker.yaml", config.string(), 78, out, ref,
                               {"trials.csv", "trajectory.csv", "modules.json"});
}
