// Walker checkpoints (sim/walker/walker_checkpoint.hpp): a seed of the
// library runner resumed part way through ends exactly as one never stopped,
// a finished seed is restored whole, the learner round-trips bit for bit, and
// a checkpoint that does not fit (other derived modules, a cut log, a bad row)
// is one CheckpointError naming the file, changing nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../support/scratch.hpp"
#include "mosaic/task/checkpoint.hpp"
#include "walker_agent.hpp"
#include "walker_checkpoint.hpp"
#include "walker_experiment.hpp"
#include "walker_starts.hpp"

using namespace mosaic;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = mosaic::test::scratch(fs::temp_directory_path() / ("mosaic-walker-checkpoint-" + std::to_string(::getpid()))) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

WalkerExperimentConfig config(int trials) {
  WalkerExperimentConfig c = load_walker_config(std::string(MOSAIC_SOURCE_DIR) + "/launch_scripts/walker.yaml");
  c.trials = trials;
  c.propagate();
  return c;
}

const WalkerModules& modules() {
  static const WalkerModules m = [] {
    const WalkerExperimentConfig c = config(10);
    return pretrain_walker(c, c.quick_pretraining, 0);
  }();
  return m;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream o;
  o << f.rdbuf();
  return o.str();
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

/// Every trial row, sample and count of two seeds' results, bit for bit.
void expect_same_seed(const WalkerSeedResult& a, const WalkerSeedResult& b) {
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (size_t i = 0; i < a.trials.size(); ++i)
    EXPECT_TRUE(same_bits(walker_trial_row({a.trials[i], 0, 0}), walker_trial_row({b.trials[i], 0, 0}))) << "trial " << i;
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i)
    EXPECT_TRUE(same_bits(walker_sample_row({a.seed, 0, a.trajectory[i]}), walker_sample_row({b.seed, 0, b.trajectory[i]})))
        << "sample " << i;
  EXPECT_EQ(a.control_steps, b.control_steps);
  EXPECT_EQ(a.starts.draws, b.starts.draws);
  EXPECT_EQ(a.modules.samples, b.modules.samples);
  EXPECT_TRUE(a.modules.reward_by_swing == b.modules.reward_by_swing);
  ASSERT_EQ(a.modules.rl.modules(), b.modules.rl.modules());
  EXPECT_EQ(derived_modules_fingerprint(a.modules.rl), derived_modules_fingerprint(b.modules.rl));
}

/// Trials of the walker under `agent` from the seed's starts [first, last),
/// as the library runner runs them; every action, to compare two agents.
std::vector<double> run_trials(WalkerAgent& agent, const WalkerExperimentConfig& c, int first, int last) {
  const WalkerStarts starts = walker_trial_starts(c.plant, c.task, last, 0);
  std::vector<double> out;
  for (int trial = first; trial < last; ++trial) {
    WalkerTrial run(c.plant, c.task, starts.states[trial]);
    agent.begin_trial();
    WalkerObservation o;
    o.u_prev.resize(1);
    while (true) {
      o.x = run.state().x;
      o.wants_action = !run.done();
      const double u = agent.step(o);
      if (!o.wants_action) break;
      out.push_back(u);
      o.x_prev = run.state().x;
      o.r_prev = run.apply(u);
      o.u_prev[0] = run.applied_torque();
      o.has_transition = true;
    }
  }
  return out;
}

WalkerAgent agent_of(const WalkerExperimentConfig& c, const LqrModuleBank& rl) {
  return WalkerAgent(c.plant.dt, c.arbiter, modules().reward, modules().forward, rl);
}

/// `agent`'s learner after the seed's first `trials` trials, saved and written to <dir>/agent.ckpt.
std::pair<Checkpoint, std::string> saved_after(WalkerAgent& agent, const WalkerExperimentConfig& c, int trials, const std::string& dir) {
  run_trials(agent, c, 0, trials);
  Checkpoint saved;
  saved.header = {"walker", "key", "agent", 0, trials};
  agent.save_learned(saved);
  const std::string path = (fresh_dir(dir) / "agent.ckpt").string();
  write_checkpoint(path, saved);
  return {saved, path};
}

}  // namespace

// The key of a checkpoint is the caller's: a run of 4 trials checkpointed
// under it is, to a run of 7 trials with the same key, a seed stopped after
// trial 4 (the trial starts are drawn in order, so the first 4 are the same).
TEST(WalkerCheckpoint, ASeedResumedPartWayEndsAsOneNeverStopped) {
  const WalkerExperimentConfig c4 = config(4), c7 = config(7);
  const WalkerPretraining& pre = c7.quick_pretraining;
  const WalkerSeedResult plain = run_walker_seed(c7, pre, 0);
  SeedCheckpointing ck{fresh_dir("midway").string(), "key", 2, false};
  run_walker_seed(c4, pre, 0, &ck);
  CheckpointWriter::instance().drain();
  ASSERT_TRUE(fs::exists(seed_checkpoint_path(ck.dir, 0)));
  EXPECT_NE(slurp(seed_checkpoint_path(ck.dir, 0)).find("\nblock 4\n"), std::string::npos);
  ck.resume = true;
  const WalkerSeedResult resumed = run_walker_seed(c7, pre, 0, &ck);  // trials 4-6 after the checkpoint's 0-3
  CheckpointWriter::instance().drain();
  expect_same_seed(plain, resumed);
  EXPECT_NE(slurp(seed_checkpoint_path(ck.dir, 0)).find("\nblock 7\n"), std::string::npos);
  // Finished: restored whole from the checkpoint and its logs, nothing run.
  const WalkerSeedResult again = run_walker_seed(c7, pre, 0, &ck);
  expect_same_seed(plain, again);
}

TEST(WalkerCheckpoint, TheLearnerRoundTripsBitForBitAndContinuesTheSameRun) {
  const WalkerExperimentConfig c = config(6);
  WalkerAgent a = agent_of(c, modules().rl);
  const auto [saved, path] = saved_after(a, c, 3, "agent");
  EXPECT_TRUE(saved.has("agent.rl.derived"));
  const Checkpoint loaded = read_checkpoint(path, saved.header);
  WalkerAgent b = agent_of(c, modules().rl);
  b.restore_learned(loaded);
  EXPECT_TRUE(a.reward().bank().weights(0) == b.reward().bank().weights(0));
  EXPECT_TRUE(same_bits(run_trials(a, c, 3, 6), run_trials(b, c, 3, 6)));
  Checkpoint after_a, after_b;
  a.save_learned(after_a);
  b.save_learned(after_b);
  EXPECT_EQ(after_a.integers(), after_b.integers());
  EXPECT_TRUE(after_a.matrix("agent.arbiter.counts") == after_b.matrix("agent.arbiter.counts"));
}

// LQR modules derived with another tau are not the checkpoint's: refused,
// naming the file, and the learner keeps its own state.
TEST(WalkerCheckpoint, OtherDerivedModulesAreRefusedAndNothingChanges) {
  const WalkerExperimentConfig c = config(4);
  WalkerAgent a = agent_of(c, modules().rl);
  const auto [saved, path] = saved_after(a, c, 2, "derived");
  LqrDerivation other = c.lqr;
  other.tau = 0.5;
  WalkerAgent b = agent_of(c, derive_lqr_modules(modules().reward, modules().forward, other));
  Checkpoint before;
  b.save_learned(before);
  try {
    b.restore_learned(read_checkpoint(path, saved.header));
    FAIL() << "restored a checkpoint of other value modules";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("LQR-derived value modules differ"), std::string::npos) << e.what();
  }
  Checkpoint after;
  b.save_learned(after);
  EXPECT_TRUE(before.matrix("agent.arbiter.counts") == after.matrix("agent.arbiter.counts"));
  EXPECT_FALSE(saved.matrix("agent.arbiter.counts") == after.matrix("agent.arbiter.counts"));
}

// A seed's checkpoint cut short, or its trial log changed, stops the resume
// with one CheckpointError naming the file.
TEST(WalkerCheckpoint, ACorruptCheckpointOrLogIsAnErrorNamingTheFile) {
  const WalkerExperimentConfig c = config(3);
  SeedCheckpointing ck{fresh_dir("corrupt").string(), "key", 1, false};
  run_walker_seed(c, c.quick_pretraining, 0, &ck);
  CheckpointWriter::instance().drain();
  ck.resume = true;
  const auto error_of = [&] {
    try {
      run_walker_seed(c, c.quick_pretraining, 0, &ck);
    } catch (const CheckpointError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string log = seed_log_path(ck.dir, 0, "trials"), text = slurp(log);
  std::string changed = text;
  changed[changed.size() / 2] = changed[changed.size() / 2] == '1' ? '2' : '1';
  std::ofstream(log, std::ios::binary) << changed;
  std::string e = error_of();
  EXPECT_NE(e.find(log), std::string::npos) << e;
  EXPECT_NE(e.find("hash differs"), std::string::npos) << e;
  std::ofstream(log, std::ios::binary) << text;
  EXPECT_EQ(error_of(), "");
  const std::string path = seed_checkpoint_path(ck.dir, 0), ckpt = slurp(path);
  std::ofstream(path, std::ios::binary) << ckpt.substr(0, ckpt.size() / 2);
  e = error_of();
  EXPECT_NE(e.find(path), std::string::npos) << e;
  // Another run's key (another tau, say): refused, naming the key.
  std::ofstream(path, std::ios::binary) << ckpt;
  ck.key = "other";
  e = error_of();
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("content key"), std::string::npos) << e;
}

TEST(WalkerCheckpoint, RowsRoundTripAndABadFieldIsNamed) {
  const WalkerExperimentConfig c = config(2);
  WalkerSeedResult r = run_walker_seed(c, c.quick_pretraining, 0);
  const int K = c.arbiter.rl_modules;
  const std::vector<double> row = walker_trial_row({r.trials[0], 57, 12});
  const WalkerTrialRow back = walker_trial_from_row(row, K, "log", 0);
  EXPECT_TRUE(same_bits(walker_trial_row(back), row));
  EXPECT_EQ(back.control_steps, 57);
  EXPECT_EQ(back.samples, 12);
  ASSERT_FALSE(r.trajectory.empty());
  const std::vector<double> sample = walker_sample_row({0, 3, r.trajectory[0]});
  EXPECT_TRUE(same_bits(walker_sample_row(walker_sample_from_row(sample, K, "log", 0)), sample));
  std::vector<double> bad = row;
  bad[4] = 2.0;  // fell
  try {
    walker_trial_from_row(bad, K, "the-log", 4);
    FAIL() << "a fell value of 2 was taken";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("the-log: row 5: fell"), std::string::npos) << e.what();
  }
  EXPECT_THROW(walker_trial_from_row(std::vector<double>(row.begin(), row.end() - 1), K, "log", 0), CheckpointError);
}
