// Three hosts on one machine (issue 14, "Also"): network namespaces made by
// launch_scripts/netns_hosts, joined by veth links to a bridge in a namespace
// of their own, each "host" with one address 10.201.0.i and no route out, so
// no DDS sample reaches the machine's real interfaces. The plant, the
// learners and the recorder run one per host from the shipped
// launch_scripts/pendulum_three_hosts.yaml (the unicast profile: each host
// takes the listed interface it has and finds the others by unicast peers),
// each container started by hand as on real hosts.
// - The run gives the library runner's trials.csv byte for byte, on Cyclone
//   DDS and on Fast DDS.
// - The learners' link cut for 2 s mid-run (its bridge port down, then up):
//   the plant misses its 1 s Action deadline, publishes the stalled State
//   again, the step completes once the link is back, the misses are counted
//   in summary.json, and trials.csv is still the library runner's. Every run
//   has a time limit: a hang fails the test and its processes are killed.
// Needs root (ip netns); skipped with a message otherwise. Each test makes its
// namespaces under a name of its own process id and removes them on every
// path (a guard object; namespaces left by a killed test process are removed
// by the next run), and its containers end with the test process
// (MOSAIC_LAUNCHER_PID: PR_SET_PDEATHSIG).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../../support/child_process.hpp"
#include "../../support/shell.hpp"

namespace fs = std::filesystem;

namespace {

using mosaic::test::sh;
using mosaic::test::slurp;
using mosaic::testing::ChildProcess;

const std::string kSource = MOSAIC_SOURCE_DIR;
const std::string kScript = kSource + "/launch_scripts/netns_hosts";
const std::string kPrefix = "mosaic-t";  // namespaces mosaic-t<pid>-h1 .. and mosaic-t<pid>-sw

fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-netns", name); }

std::string ip_binary() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
    if (::access(p, X_OK) == 0) return p;
  return "";
}

/// "" when this machine lets a test make network namespaces, else why not.
std::string why_no_namespaces() {
  if (::geteuid() != 0) return "not root (ip netns needs CAP_SYS_ADMIN)";
  if (ip_binary().empty()) return "no ip command (Debian package iproute2)";
  const std::string probe = kPrefix + std::to_string(::getpid()) + "-probe";
  if (sh("ip netns add " + probe + " > /dev/null 2>&1") != 0) return "ip netns add failed (no network namespaces here)";
  sh("ip netns del " + probe + " > /dev/null 2>&1");
  return "";
}

/// Removes the namespaces of earlier test processes that are gone (a test
/// killed by ctest's timeout cannot run its guard's destructor).
void remove_stale_namespaces() {
  FILE* f = ::popen("ip netns list 2>/dev/null", "r");
  if (!f) return;
  std::set<std::string> sets;
  char line[512];
  while (std::fgets(line, sizeof line, f)) {
    const std::string name = std::string(line).substr(0, std::string(line).find_first_of(" \n"));
    if (name.rfind(kPrefix, 0) != 0) continue;
    const std::string rest = name.substr(kPrefix.size());
    const auto dash = rest.find('-');
    const std::string pid = rest.substr(0, dash);
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (::kill(std::stoi(pid), 0) != 0) sets.insert(kPrefix + pid);
  }
  ::pclose(f);
  for (const auto& s : sets) sh(kScript + " down " + s + " > /dev/null 2>&1");
}

/// N hosts as namespaces for the life of the object.
class Hosts {
 public:
  Hosts(int n, const fs::path& log) : name_(kPrefix + std::to_string(::getpid())) {
    remove_stale_namespaces();
    sh(kScript + " down " + name_ + " > /dev/null 2>&1");
    made_ = sh(kScript + " up " + name_ + " " + std::to_string(n) + " > " + log.string() + " 2>&1") == 0;
  }
  ~Hosts() { sh(kScript + " down " + name_ + " > /dev/null 2>&1"); }
  Hosts(const Hosts&) = delete;
  Hosts& operator=(const Hosts&) = delete;
  bool made() const { return made_; }
  const std::string& name() const { return name_; }
  std::string ns(int i) const { return name_ + "-h" + std::to_string(i); }
  /// Host i's link to the bridge, down (false) or up (true).
  bool set_link(int i, bool up) const {
    return sh("ip -n " + name_ + "-sw link set h" + std::to_string(i) + (up ? " up" : " down")) == 0;
  }

 private:
  std::string name_;
  bool made_ = false;
};

/// The library runner's trials.csv for --quick --seeds 2 (the reference every run must equal).
const std::string& reference() {
  static const std::string ref = [] {
    const fs::path out = temp("library");
    EXPECT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 2 --out " +
                 out.string() + " > /dev/null"),
              0);
    return slurp(out / "trials.csv");
  }();
  return ref;
}

/// The shipped three-host file with absolute paths (and the plant's parameters, if any).
fs::path launch_file(const fs::path& dir, const std::string& plant_parameters) {
  std::string text = slurp(kSource + "/launch_scripts/pendulum_three_hosts.yaml");
  std::vector<std::pair<std::string, std::string>> edits = {
      {"parameters: pendulum.yaml", "parameters: " + kSource + "/launch_scripts/pendulum.yaml"},
      {"qos: qos.yaml", "qos: " + kSource + "/launch_scripts/qos.yaml"}};
  if (!plant_parameters.empty())
    edits.push_back({"{plugin: mosaic::PendulumPlant, name: plant}",
                     "{plugin: mosaic::PendulumPlant, name: plant, ros__parameters: " + plant_parameters + "}"});
  for (const auto& [a, b] : edits) {
    const auto at = text.find(a);
    EXPECT_NE(at, std::string::npos) << a;
    if (at != std::string::npos) text.replace(at, a.size(), b);
  }
  const fs::path p = dir / "three_hosts.yaml";
  std::ofstream(p) << text;
  return p;
}

/// One container per host: plant on host 1, learners on 2, recorder on 3.
struct HostRun {
  std::vector<ChildProcess> procs;
  std::vector<std::string> names = {"plant", "learners", "recorder"};
  ~HostRun() {
    for (auto& p : procs) mosaic::testing::stop(p);
  }
};

/// checkpoints: every container writes its part every block into dir/run/checkpoints.
void start(HostRun& run, const Hosts& hosts, const fs::path& file, const fs::path& dir, const std::string& vendor, bool checkpoints) {
  // The containers end with this process even if it is killed (container_main: PR_SET_PDEATHSIG).
  ::setenv("MOSAIC_LAUNCHER_PID", std::to_string(::getpid()).c_str(), 1);
  for (int i = 0; i < 3; ++i) {
    std::vector<std::string> args = {ip_binary(), "netns", "exec", hosts.ns(i + 1), MOSAIC_CONTAINER_BIN, "--launch", file.string(),
                                     "--process", run.names[i], "--dds", vendor, "--quick", "--seeds", "2",
                                     "--ns", "hosts_t" + std::to_string(::getpid()), "--ready-timeout", "120"};
    if (run.names[i] == "recorder" || checkpoints) args.insert(args.end(), {"--out", (dir / "run").string()});
    if (checkpoints) args.insert(args.end(), {"--checkpoint-every", "1"});
    run.procs.push_back(mosaic::testing::spawn(args, (dir / (run.names[i] + ".log")).string()));
  }
  ::unsetenv("MOSAIC_LAUNCHER_PID");
}

/// Every container's exit status (-1: killed at the time limit), its log in `logs`.
std::vector<int> wait_all(HostRun& run, double seconds, std::string& logs) {
  std::vector<int> rc;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (auto& p : run.procs) {
    const double left = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
    rc.push_back(mosaic::testing::wait_for(p, std::max(left, 0.1)));
  }
  for (size_t i = 0; i < run.procs.size(); ++i) logs += "--- " + run.names[i] + ":\n" + slurp(run.procs[i].out_file);
  return rc;
}

void expect_three_hosts_equal_the_library(const std::string& vendor) {
  const std::string why = why_no_namespaces();
  if (!why.empty()) GTEST_SKIP() << "three hosts as network namespaces: " << why;
  const fs::path dir = temp("equal-" + vendor);
  Hosts hosts(3, dir / "netns.log");
  ASSERT_TRUE(hosts.made()) << slurp(dir / "netns.log");
  ASSERT_FALSE(reference().empty());
  HostRun run;
  start(run, hosts, launch_file(dir, ""), dir, vendor, false);
  std::string logs;
  const std::vector<int> rc = wait_all(run, 150, logs);
  for (size_t i = 0; i < rc.size(); ++i) EXPECT_EQ(rc[i], 0) << run.names[i] << " (-1: still running after 150 s, killed)\n" << logs;
  EXPECT_NE(logs.find("ready on " + vendor), std::string::npos) << logs;
  EXPECT_EQ(slurp(dir / "run" / "trials.csv"), reference()) << "three hosts on " << vendor << " differ from the library runner";
  EXPECT_NE(slurp(dir / "run" / "summary.json").find("\"deadline_misses\": 0"), std::string::npos) << slurp(dir / "run" / "summary.json");
}

}  // namespace

TEST(ThreeHosts, PlantLearnersAndRecorderOnThreeHostsEqualTheLibraryRunnerCyclone) { expect_three_hosts_equal_the_library("cyclonedds"); }

TEST(ThreeHosts, PlantLearnersAndRecorderOnThreeHostsEqualTheLibraryRunnerFastdds) { expect_three_hosts_equal_the_library("fastdds"); }

TEST(ThreeHosts, TheLearnersLinkCutForTwoSecondsCostsDeadlineMissesNotTheBytes) {
  const std::string why = why_no_namespaces();
  if (!why.empty()) GTEST_SKIP() << "three hosts as network namespaces: " << why;
  const fs::path dir = temp("cut");
  Hosts hosts(3, dir / "netns.log");
  ASSERT_TRUE(hosts.made()) << slurp(dir / "netns.log");
  ASSERT_FALSE(reference().empty());
  HostRun run;
  // A 1 s deadline, so a 2 s cut misses it; checkpoints every block, so the
  // test can see the lock-step under way (the plant's file of seed 0, block 1).
  start(run, hosts, launch_file(dir, "{action_deadline: 1.0, deadline_misses_to_fail: 60}"), dir, "cyclonedds", true);
  const fs::path block1 = dir / "run" / "checkpoints" / "plant_seed0_block1.ckpt";
  const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(block1) && std::chrono::steady_clock::now() < limit) {
    bool ended = false;
    for (auto& p : run.procs) {
      siginfo_t info{};
      ended = ended || (::waitid(P_PID, static_cast<id_t>(p.pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid != 0);
    }
    if (ended) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(fs::exists(block1)) << "the run did not reach block 1\n" << slurp(dir / "plant.log") << slurp(dir / "learners.log");
  ASSERT_TRUE(hosts.set_link(2, false));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_TRUE(hosts.set_link(2, true));
  std::string logs;
  const std::vector<int> rc = wait_all(run, 150, logs);
  for (size_t i = 0; i < rc.size(); ++i) EXPECT_EQ(rc[i], 0) << run.names[i] << " (-1: still running after 150 s, killed)\n" << logs;
  EXPECT_NE(logs.find("publishing State("), std::string::npos) << logs;
  EXPECT_EQ(slurp(dir / "run" / "trials.csv"), reference()) << "the run with a cut link differs from the library runner";
  const std::string summary = slurp(dir / "run" / "summary.json");
  EXPECT_NE(summary.find("\"deadline_misses\""), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"deadline_misses\": 0"), std::string::npos) << "the cut was not counted: " << summary;
}

// The seed sweep of issue 12 over three hosts (pendulum_sweep_hosts.yaml):
// the recorder and pipeline 0 on host 1, pipelines 1 and 2 on hosts 2 and 3,
// every container started by hand from the one file; the gathered
// trials.csv equals the library runner's.
TEST(ThreeHosts, ASeedSweepWithOnePipelinePerHostMatchesTheLibraryRunner) {
  const std::string why = why_no_namespaces();
  if (!why.empty()) GTEST_SKIP() << "three hosts as network namespaces: " << why;
  const fs::path dir = temp("sweep");
  Hosts hosts(3, dir / "netns.log");
  ASSERT_TRUE(hosts.made()) << slurp(dir / "netns.log");
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 3 --out " +
               (dir / "library").string() + " > /dev/null"),
            0);
  std::string text = slurp(kSource + "/launch_scripts/pendulum_sweep_hosts.yaml");
  for (const auto& [a, b] : {std::pair<std::string, std::string>{"parameters: pendulum.yaml", "parameters: " + kSource + "/launch_scripts/pendulum.yaml"},
                             {"qos: qos.yaml", "qos: " + kSource + "/launch_scripts/qos.yaml"}}) {
    const auto at = text.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    text.replace(at, a.size(), b);
  }
  const fs::path file = dir / "sweep_hosts.yaml";
  std::ofstream(file) << text;
  HostRun run;
  run.names = {"recorder", "seeds_p0", "seeds_p1", "seeds_p2"};
  ::setenv("MOSAIC_LAUNCHER_PID", std::to_string(::getpid()).c_str(), 1);
  for (int i = 0; i < 4; ++i) {
    std::vector<std::string> args = {ip_binary(), "netns", "exec", hosts.ns(i == 0 ? 1 : i), MOSAIC_CONTAINER_BIN, "--launch", file.string(),
                                     "--quick", "--seeds", "3", "--ns", "sweep_t" + std::to_string(::getpid()), "--ready-timeout", "120"};
    if (i == 0) args.insert(args.end(), {"--process", "recorder", "--out", (dir / "run").string()});
    else args.insert(args.end(), {"--process", "seeds", "--pipeline", std::to_string(i - 1)});
    run.procs.push_back(mosaic::testing::spawn(args, (dir / (run.names[i] + ".log")).string()));
  }
  ::unsetenv("MOSAIC_LAUNCHER_PID");
  std::string logs;
  const std::vector<int> rc = wait_all(run, 150, logs);
  for (size_t i = 0; i < rc.size(); ++i) EXPECT_EQ(rc[i], 0) << run.names[i] << " (-1: still running after 150 s, killed)\n" << logs;
  EXPECT_EQ(slurp(dir / "run" / "trials.csv"), slurp(dir / "library" / "trials.csv")) << "the sweep over three hosts differs from the library runner";
}
