// Checkpoint and resume (issue 14, item 4): a run killed with SIGKILL at a
// random point and resumed from its checkpoints writes the same bytes as a
// run that was never stopped, for the library runners and for distributed
// runs (launcher and every container killed), pendulum and walker. A resume with other options is
// refused naming the checkpoint and the mismatch. Each test ends every
// process it starts; DDS runs are on loopback in a namespace of their own.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../support/child_process.hpp"
#include "../support/shell.hpp"

namespace fs = std::filesystem;
using mosaic::test::count_processes;
using mosaic::test::sh;
using mosaic::test::slurp;

namespace {

const std::string kSource = MOSAIC_SOURCE_DIR;
const std::string kConfig = kSource + "/launch_scripts/pendulum.yaml";
const std::string kWalkerConfig = kSource + "/launch_scripts/walker.yaml";

fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-checkpoint", name); }

/// A random delay in [0, max_ms] ms; the seed is printed so a failure can be replayed.
std::chrono::milliseconds random_delay(int max_ms) {
  const unsigned seed = std::random_device{}();
  std::printf("random kill delay seed %u\n", seed);
  std::mt19937 g(seed);
  return std::chrono::milliseconds(std::uniform_int_distribution<int>(0, max_ms)(g));
}

bool wait_for_file(const fs::path& p, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!fs::exists(p)) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

/// The pids of the children of `parent` (from /proc).
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = slurp(e.path() / "stat");
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    int ppid = 0;
    char state = 0;
    if (std::sscanf(stat.c_str() + close + 1, " %c %d", &state, &ppid) == 2 && ppid == parent) out.push_back(std::stoi(name));
  }
  return out;
}

/// A library runner `bin` with `args`, run once uninterrupted and once killed
/// with SIGKILL at a random moment of the `max_delay_ms` after its first
/// checkpoint `first` appears; a resume with another tau is refused naming the
/// checkpoint and the key; the resume itself writes `files` as the
/// uninterrupted run did, byte for byte.
void kill_and_resume_library_runner(const std::string& bin, const std::vector<std::string>& args, const std::string& name,
                                    const std::string& first, int max_delay_ms, const std::vector<std::string>& files) {
  const fs::path plain = temp(name + "-plain"), killed = temp(name + "-killed"), logs = temp(name + "-logs");
  std::string common;
  for (const auto& a : args) common += " " + a;
  const auto plain_start = std::chrono::steady_clock::now();
  ASSERT_EQ(sh(bin + common + " --checkpoint-every 0 --out " + plain.string() + " > /dev/null 2>&1"), 0);
  const auto plain_took = std::chrono::steady_clock::now() - plain_start;
  std::vector<std::string> argv{bin};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--out", killed.string()});
  const auto killed_start = std::chrono::steady_clock::now();
  mosaic::testing::ChildProcess run = mosaic::testing::spawn(argv, (logs / "killed.log").string());
  ASSERT_GT(run.pid, 0);
  const bool started = wait_for_file(killed / "checkpoints" / first, 120);
  // In the first max_delay_ms, or in the first half of what the run has left
  // by the uninterrupted run's length, whichever is shorter, so that a fast
  // machine does not see the run end before the kill.
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(plain_took - (std::chrono::steady_clock::now() - killed_start));
  const int window_ms = std::max(0, std::min<int>(max_delay_ms, static_cast<int>(left.count() / 2)));
  std::printf("the uninterrupted run had %lld ms left at the first checkpoint; the kill comes in the next %d ms\n",
              static_cast<long long>(left.count()), window_ms);
  if (started) std::this_thread::sleep_for(random_delay(window_ms));
  ::kill(run.pid, SIGKILL);
  mosaic::testing::wait_for(run, 10);
  ASSERT_TRUE(started) << slurp(run.out_file);
  ASSERT_FALSE(fs::exists(killed / "trials.csv")) << "the run ended before it was killed: nothing was resumed";
  // Another tau is another run: refused, naming the checkpoint and the key.
  const std::string wrong_log = (logs / "wrong.log").string();
  EXPECT_EQ(sh(bin + common + " --tau 0.5 --resume " + killed.string() + " > " + wrong_log + " 2>&1"), 1);
  const std::string wrong = slurp(wrong_log);
  EXPECT_NE(wrong.find((killed / "checkpoints" / "seed_").string()), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("content key"), std::string::npos) << wrong;
  EXPECT_FALSE(fs::exists(killed / "trials.csv"));
  // The resume itself.
  const std::string log = (logs / "resume.log").string();
  ASSERT_EQ(sh(bin + common + " --resume " + killed.string() + " > " + log + " 2>&1"), 0) << slurp(log);
  for (const auto& f : files) {
    EXPECT_FALSE(slurp(plain / f).empty()) << f;
    EXPECT_TRUE(slurp(plain / f) == slurp(killed / f)) << f << " differs after the resume";
  }
}

}  // namespace

TEST(CheckpointResume, LibraryRunnerKilledAtARandomPointResumesToTheSameBytes) {
  kill_and_resume_library_runner(MOSAIC_PENDULUM_BIN, {"--config", kConfig, "--seeds", "2", "--jobs", "2"}, "pendulum",
                                 "seed_0.ckpt", 1000, {"trials.csv", "blocks.csv", "modules.json"});
}

// The walker's library runner: each trial is a block; 3 seeds one after
// another (about 1 s of CPU in all), killed in the 300 ms after the first
// checkpoint (or sooner where less of the run is left by then), so a kill
// finds a seed part way and later ones not begun (and the refused resume
// with another tau must not start them under its options).
TEST(CheckpointResume, WalkerLibraryRunnerKilledAtARandomPointResumesToTheSameBytes) {
  kill_and_resume_library_runner(MOSAIC_WALKER_BIN,
                                 {"--config", kWalkerConfig, "--quick", "--seeds", "3", "--trials", "100", "--jobs", "1",
                                  "--checkpoint-every", "2"},
                                 "walker", "seed_0.ckpt", 300, {"trials.csv", "trajectory.csv", "modules.json"});
}

// A corrupt checkpoint stops a resume with one line naming the file; nothing is written.
TEST(CheckpointResume, LibraryRunnerRefusesACorruptCheckpoint) {
  const std::string bin = MOSAIC_PENDULUM_BIN;
  const fs::path out = temp("corrupt"), logs = temp("corrupt-logs");
  const std::string common = " --config " + kConfig + " --quick --seeds 1";
  ASSERT_EQ(sh(bin + common + " --out " + out.string() + " > /dev/null 2>&1"), 0);
  fs::remove(out / "trials.csv");
  const fs::path ckpt = out / "checkpoints" / "seed_0.ckpt";
  const std::string text = slurp(ckpt);
  std::ofstream(ckpt, std::ios::binary) << text.substr(0, text.size() / 3);
  const std::string log = (logs / "corrupt.log").string();
  EXPECT_EQ(sh(bin + common + " --resume " + out.string() + " > " + log + " 2>&1"), 1);
  const std::string msg = slurp(log);
  EXPECT_NE(msg.find(ckpt.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("nothing was written"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
}

namespace {

/// True once every one of `components` has a block's checkpoint in `out` (so
/// a cut to resume from exists), false after `seconds`. Any block will do: a
/// component keeps only its last few (ComponentCheckpoints::kKeep), so on a
/// fast machine the first block's file can be gone before it is looked for.
bool every_component_checkpointed(const fs::path& out, const std::vector<std::string>& components, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  const fs::path dir = out / "checkpoints";
  for (;;) {
    std::vector<std::string> files;  // <component>_seed<S>_block<B>.ckpt (temporaries start with '.')
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), last; !ec && it != last; it.increment(ec)) files.push_back(it->path().filename().string());
    const auto has = [&](const std::string& c) {
      return std::any_of(files.begin(), files.end(), [&](const std::string& f) {
        return f.rfind(c + "_seed", 0) == 0 && f.size() > 5 && f.compare(f.size() - 5, 5, ".ckpt") == 0;
      });
    };
    if (std::all_of(components.begin(), components.end(), has)) return true;
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

/// A launch `file` (`containers_expected` processes), run once uninterrupted and
/// once with the launcher and every container killed with SIGKILL at a
/// random step, then `--resume`: `files` are the uninterrupted run's, byte
/// for byte. The kill comes at a random moment after every one of
/// `components` has a checkpoint, in the first `max_delay_ms` or the first
/// half of what the uninterrupted run took from that point to its end,
/// whichever is shorter: on a fast machine the walker's whole run after its
/// first block is shorter than `max_delay_ms`, and a kill after some
/// containers had ended found fewer than four (the CI run of ece5d9f).
void kill_and_resume_launch(const std::string& file, const std::string& config, const std::string& name, int domain,
                            const std::vector<std::string>& components, int max_delay_ms, const std::vector<std::string>& files,
                            size_t containers_expected = 4) {
  const fs::path plain = temp(name + "-plain"), killed = temp(name + "-killed"), logs = temp(name + "-logs");
  const std::string ns = name + "_t" + std::to_string(::getpid());
  const std::string launch = MOSAIC_LAUNCH_BIN;
  const auto args = [&](const fs::path& out) {
    return std::vector<std::string>{launch, file, "--quick", "--seeds", "2", "--domain", std::to_string(domain), "--ns", ns,
                                    "--config", config, "--checkpoint-every", "1", "--out", out.string()};
  };
  int window_ms = max_delay_ms;
  {
    mosaic::testing::ChildProcess p = mosaic::testing::spawn(args(plain), (logs / "plain.log").string());
    const bool checkpointed = every_component_checkpointed(plain, components, 120);
    const auto from = std::chrono::steady_clock::now();
    ASSERT_EQ(mosaic::testing::wait_for(p, 150), 0) << slurp(p.out_file);
    ASSERT_TRUE(checkpointed) << "the uninterrupted run wrote no checkpoint for every component: " << slurp(p.out_file);
    const auto rest = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - from);
    window_ms = std::min<int>(max_delay_ms, static_cast<int>(rest.count() / 2));
    std::printf("after its first blocks the uninterrupted run took %lld ms more; the kill comes in the next %d ms\n",
                static_cast<long long>(rest.count()), window_ms);
  }
  mosaic::testing::ChildProcess run = mosaic::testing::spawn(args(killed), (logs / "killed.log").string());
  ASSERT_GT(run.pid, 0);
  const bool started = every_component_checkpointed(killed, components, 120);
  if (started) std::this_thread::sleep_for(random_delay(window_ms));
  std::vector<pid_t> containers = children_of(run.pid);
  ::kill(run.pid, SIGKILL);
  for (pid_t c : containers) ::kill(c, SIGKILL);
  mosaic::testing::wait_for(run, 10);
  for (int i = 0; i < 200 && count_processes("[m]osaic_container.*--ns " + ns) > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(started) << slurp(run.out_file);
  EXPECT_EQ(containers.size(), containers_expected);
  EXPECT_EQ(count_processes("[m]osaic_container.*--ns " + ns), 0);
  ASSERT_FALSE(fs::exists(killed / "trials.csv")) << "the run ended before it was killed: nothing was resumed";
  std::vector<std::string> resume = args(killed);
  resume.insert(resume.end(), {"--resume", killed.string()});
  mosaic::testing::ChildProcess again = mosaic::testing::spawn(resume, (logs / "resume.log").string());
  ASSERT_EQ(mosaic::testing::wait_for(again, 150), 0) << slurp(again.out_file);
  const std::string log = slurp(again.out_file);
  EXPECT_NE(log.find("resumes after seed"), std::string::npos) << log;
  for (const auto& f : files) {
    const std::string got = slurp(killed / f);
    ASSERT_FALSE(got.empty()) << f;
    EXPECT_TRUE(got == slurp(plain / f)) << f << " differs after the resume";
  }
  EXPECT_EQ(count_processes("[m]osaic_container.*--ns " + ns), 0);
}

}  // namespace

// The distributed launch (four processes on Cyclone DDS): the launcher and
// every container killed with SIGKILL at a random step, then `--resume`:
// trials.csv is the uninterrupted run's, byte for byte.
TEST(CheckpointResume, DistributedRunKilledAtARandomStepResumesToTheSameTrials) {
  kill_and_resume_launch(kSource + "/launch_scripts/pendulum_distributed.yaml", kConfig, "ckpt", 73,
                         {"plant", "reward", "forward", "rl", "arbiter", "recorder"}, 1500, {"trials.csv", "blocks.csv"});
}

// The single-process launch, whose plant drives the fused learner step
// (framework/fused_step.hpp) a trial at a time: killed at a random step and
// resumed to the same files byte for byte. Found the plant's next trial
// keeping the lane from the recorder for a whole turn of up to 64 or 256 trials (Node::post_yielding),
// so a kill left the recorder's checkpoints five blocks behind the others',
// no block in common, and the resume started afresh.
TEST(CheckpointResume, SingleProcessRunWithThePlantDrivingTheFusedStepResumesToTheSameTrials) {
  kill_and_resume_launch(kSource + "/launch_scripts/pendulum_single_process.yaml", kConfig, "ckpt1", 100,
                         {"plant", "reward", "forward", "rl", "arbiter", "recorder"}, 1500, {"trials.csv", "blocks.csv"}, 1);
}

// The walker's distributed launch (walker plant, the generic reward, forward,
// rl and arbiter components, the walker recorder), 30 trials a seed so a kill
// lands inside the run: every file the same after the resume.
TEST(CheckpointResume, WalkerDistributedRunKilledAtARandomStepResumesToTheSameFiles) {
  std::string text = slurp(fs::path(kWalkerConfig));
  const std::string trials = "\ntrials: 10 ";
  const auto at = text.find(trials);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, trials.size(), "\ntrials: 30 ");
  const fs::path config = temp("walker-dist-config") / "walker.yaml";
  std::ofstream(config) << text;
  kill_and_resume_launch(kSource + "/launch_scripts/walker_distributed.yaml", config.string(), "wckpt", 74,
                         {"plant", "reward", "forward", "rl", "arbiter", "recorder"}, 1500,
                         {"trials.csv", "trajectory.csv", "modules.json"});
}
