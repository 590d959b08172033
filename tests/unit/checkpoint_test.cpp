// Checkpoints (components/task/checkpoint.hpp, sim/pendulum/pendulum_checkpoint.hpp):
// every learned part round-trips bit for bit and a restored learner continues
// exactly as the one it was saved from; a corrupt or mismatched file is one
// CheckpointError naming the file and the problem, and changes nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "../support/scratch.hpp"
#include "mosaic/task/checkpoint.hpp"
#include "pendulum.hpp"
#include "pendulum_agents.hpp"
#include "pendulum_checkpoint.hpp"
#include "pendulum_experiment.hpp"

using namespace mosaic;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  const fs::path dir = mosaic::test::scratch(fs::temp_directory_path() / ("mosaic-checkpoint-test-" + std::to_string(::getpid())));
  fs::create_directories(dir);
  return dir;
}

PendulumExperimentConfig config_for(Algorithm a) {
  PendulumExperimentConfig c;
  c.agent.algorithm = a;
  c.propagate();
  return c;
}

const PretrainedModules& modules() {
  static const PretrainedModules m = [] {
    PendulumExperimentConfig c;
    std::mt19937_64 rng = seed_stream(0, 1);
    return pretrain_pendulum_modules(c, c.quick_pretraining, rng);
  }();
  return m;
}

/// `trials` trials of the agent on the plant, as the library runner runs them;
/// returns every action, so two agents can be compared step by step.
std::vector<double> run_trials(PendulumAgent& agent, const PendulumExperimentConfig& c, std::mt19937_64& rng, int trials) {
  const sim::Pendulum plant(c.plant);
  std::vector<double> out;
  for (int t = 0; t < trials; ++t) {
    Eigen::Vector2d x = random_initial_state(c.task, rng);
    agent.begin_trial();
    AgentObservation o;
    o.x = x;
    o.u_prev.resize(1);
    for (int k = 0; k < 40; ++k) {
      const double T = plant.clip(agent.step(o));
      out.push_back(T);
      const double r = sim::pendulum_reward(c.task, sim::SubEnvironment::blue, x, T);
      const Eigen::Vector2d next = plant.step(x, T, true, rng);
      o.has_transition = true;
      o.x_prev = x;
      o.u_prev[0] = T;
      o.r_prev = r;
      o.x = x = next;
    }
    o.wants_action = false;
    agent.step(o);
    out.insert(out.end(), agent.td_errors().data(), agent.td_errors().data() + agent.td_errors().size());
    agent.terminal(x, -1.0, 3);  // exercises the terminal update too
  }
  return out;
}

void expect_same(const Checkpoint& a, const Checkpoint& b) {
  EXPECT_EQ(a.integers(), b.integers());
  EXPECT_EQ(a.rngs(), b.rngs());
  ASSERT_EQ(a.matrices().size(), b.matrices().size());
  for (const auto& [name, M] : a.matrices()) {
    ASSERT_TRUE(b.matrices().count(name)) << name;
    const Eigen::MatrixXd& N = b.matrices().at(name);
    ASSERT_EQ(M.rows(), N.rows()) << name;
    ASSERT_EQ(M.cols(), N.cols()) << name;
    EXPECT_EQ(0, std::memcmp(M.data(), N.data(), sizeof(double) * M.size())) << name << " differs in a bit";
  }
}

const CheckpointHeader kHeader{"pendulum", "0123456789abcdef", "seed", 0, 3};

std::string error_of(const std::string& path, const CheckpointHeader& h = kHeader) {
  try {
    read_checkpoint(path, h);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream o;
  o << f.rdbuf();
  return o.str();
}

void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

}  // namespace

class CheckpointOfAgent : public ::testing::TestWithParam<Algorithm> {};

// Every learner: the learned state written, read and restored into an agent
// built the same way is the same bits, and the two agents then act the same
// on every step (the run continues bit for bit).
TEST_P(CheckpointOfAgent, RoundTripsBitForBitAndContinuesTheSameRun) {
  const PendulumExperimentConfig c = config_for(GetParam());
  std::mt19937_64 agent_rng = seed_stream(0, 2), plant_rng = seed_stream(0, 3);
  auto a = make_pendulum_agent(c.agent, modules().reward, modules().forward, agent_rng);
  run_trials(*a, c, plant_rng, 3);
  Checkpoint saved;
  saved.header = kHeader;
  a->save_learned(saved);
  saved.put_rng("plant_rng", plant_rng);
  put_pretrained(saved, modules());
  const std::string path = (temp_dir() / ("agent-" + std::string(name(GetParam())) + ".ckpt")).string();
  write_checkpoint(path, saved);
  const Checkpoint loaded = read_checkpoint(path, kHeader);
  expect_same(saved, loaded);
  EXPECT_EQ(loaded.header.block, 3);

  std::mt19937_64 other_rng = seed_stream(0, 2);
  auto b = make_pendulum_agent(c.agent, modules().reward, modules().forward, other_rng);
  b->restore_learned(loaded);
  Checkpoint again;
  b->save_learned(again);
  Checkpoint first;
  a->save_learned(first);
  expect_same(first, again);
  PretrainedModules p{RewardModuleBank(pendulum_state_space(), 1, c.reward), ForwardModuleBank(pendulum_state_space(), 1, c.forward),
                      {}, {}, 0.0, 0.0, 0};
  restore_pretrained(loaded, p);
  Checkpoint pa, pb;
  put_pretrained(pa, modules());
  put_pretrained(pb, p);
  expect_same(pa, pb);

  std::mt19937_64 rng_a = plant_rng, rng_b = loaded.rng("plant_rng");
  EXPECT_TRUE(rng_a == rng_b);
  const std::vector<double> ua = run_trials(*a, c, rng_a, 2), ub = run_trials(*b, c, rng_b, 2);
  ASSERT_EQ(ua.size(), ub.size());
  EXPECT_EQ(0, std::memcmp(ua.data(), ub.data(), sizeof(double) * ua.size()));
}

INSTANTIATE_TEST_SUITE_P(AllLearners, CheckpointOfAgent,
                         ::testing::Values(Algorithm::mosaic_mr, Algorithm::flat, Algorithm::mmrl),
                         [](const auto& info) { return std::string(info.param == Algorithm::mosaic_mr ? "mosaic_mr" : name(info.param)); });

// The arbiter's E^c crosses trials when reset_each_trial is false: it is part
// of the checkpoint and comes back exactly.
TEST(Checkpoint, ArbiterCountsAndLowPassedErrorRoundTrip) {
  ArbiterParams p;
  p.reset_each_trial = false;
  Arbiter a(p);
  const Eigen::VectorXd lr = Eigen::VectorXd::Constant(4, 0.25), lf = Eigen::Vector4d(0.1, 0.2, 0.3, 0.4);
  for (int k = 0; k < 7; ++k) a.observe(Eigen::Vector4d(0.3 * k, -0.1, 0.7, 1.0 / (k + 1)), lr, lf);
  Checkpoint c;
  c.header = kHeader;
  put_arbiter(c, "arbiter", a);
  const std::string path = (temp_dir() / "arbiter.ckpt").string();
  write_checkpoint(path, c);
  Arbiter b(p);
  restore_arbiter(read_checkpoint(path, kHeader), "arbiter", b);
  EXPECT_EQ(a.counts(), b.counts());
  EXPECT_EQ(a.low_passed_error(), b.low_passed_error());
  EXPECT_EQ(a.prior(lr, lf), b.prior(lr, lf));
}

// A finished trial log: rows round-trip exactly; the checkpoint's cut
// (length, hash) finds a changed or cut-short log; a reopened log drops what
// was written after the cut.
TEST(Checkpoint, TrialLogKeepsExactlyTheCheckpointsPrefix) {
  const std::string path = (temp_dir() / "log.trials").string();
  TrialRecord t;
  t.seed = 2;
  t.block = 5;
  t.trial = 7;
  t.sub_environment = sim::SubEnvironment::green;
  t.cumulative_reward = 8.123456789012345;
  t.over_rotated = true;
  t.steps = 17;
  t.mean_lambda_c = {0.1, 0.2, 0.3, 0.4};
  t.mean_td2 = {1e-300, 2.5, 3.0 / 7.0, 4.0};
  AppendLog log;
  log.open(path);
  log.append(format_row(trial_row(t)));
  log.sync();
  const auto bytes = log.bytes(), hash = log.hash();
  log.append(format_row(trial_row(t)));  // after the cut
  log.sync();
  const auto rows = parse_rows(read_log_prefix(path, bytes, hash), path, trial_row_width(4));
  ASSERT_EQ(rows.size(), 1u);
  const TrialRecord back = trial_from_row(rows[0], 4, path, 0);
  EXPECT_EQ(trial_row(back), trial_row(t));
  AppendLog reopened;
  reopened.open(path, bytes, hash);
  EXPECT_EQ(fs::file_size(path), bytes);
  // A changed byte inside the prefix.
  std::string text = slurp(path);
  text[3] = text[3] == '1' ? '2' : '1';
  spit(path, text);
  EXPECT_THROW(read_log_prefix(path, bytes, hash), CheckpointError);
  try {
    read_log_prefix(path, bytes + 100, hash);
    ADD_FAILURE() << "a short log was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  spit(path, "0x1p+0 nan\n");
  EXPECT_THROW(parse_rows(slurp(path), path, 2), CheckpointError);
}

// Corrupt and mismatched files: one clear error naming the file (and the line
// and the problem); a huge size is refused before anything is allocated.
TEST(Checkpoint, ACorruptOrMismatchedFileIsOneErrorNamingTheFile) {
  const fs::path dir = temp_dir();
  const std::string good_path = (dir / "good.ckpt").string();
  {
    const PendulumExperimentConfig c = config_for(Algorithm::mosaic_mr);
    std::mt19937_64 rng = seed_stream(0, 2);
    auto a = make_pendulum_agent(c.agent, modules().reward, modules().forward, rng);
    Checkpoint ck;
    ck.header = kHeader;
    a->save_learned(ck);
    ck.put_rng("plant_rng", rng);
    ck.put_integer("trials", 300);
    write_checkpoint(good_path, ck);
  }
  ASSERT_EQ(error_of(good_path), "");
  const std::string good = slurp(good_path);
  const auto variant = [&](const std::string& name, const std::string& text) {
    const std::string p = (dir / name).string();
    spit(p, text);
    return p;
  };
  const auto expect_error = [&](const std::string& p, const std::string& words, const CheckpointHeader& h = kHeader) {
    const std::string e = error_of(p, h);
    EXPECT_NE(e.find(p), std::string::npos) << "no file name in: " << e;
    EXPECT_NE(e.find(words), std::string::npos) << "expected '" << words << "' in: " << e;
  };
  // Truncated anywhere: in the middle of a line, or after a whole line.
  expect_error(variant("cut_mid.ckpt", good.substr(0, good.size() / 2)), "cut short");
  const size_t last_line = good.rfind("\nend ");
  expect_error(variant("cut_line.ckpt", good.substr(0, last_line + 1)), "without 'end'");
  {
    std::string t = good;
    t.replace(0, std::string("mosaic-checkpoint 1").size(), "mosaic-checkpoint 2");
    expect_error(variant("version.ckpt", t), "format version 2");
  }
  CheckpointHeader other = kHeader;
  other.task = "walker";
  expect_error(good_path, "task 'pendulum'", other);
  other = kHeader;
  other.key = "fedcba9876543210";
  expect_error(good_path, "content key", other);
  other = kHeader;
  other.seed = 4;
  expect_error(good_path, "seed 0", other);
  other = kHeader;
  other.part = "plant";
  expect_error(good_path, "'seed'", other);
  {
    std::string t = good;
    const size_t at = t.find(" 0x", t.find("matrix agent.rl.0.W"));
    t.replace(at + 1, t.find(' ', at + 1) - at - 1, "nan");
    expect_error(variant("nan.ckpt", t), "not finite");
  }
  {
    std::string t = good;
    const size_t at = t.find("matrix agent.rl.0.W ");
    const size_t sizes = at + std::string("matrix agent.rl.0.W ").size();
    t.replace(sizes, t.find(' ', t.find(' ', sizes) + 1) - sizes, "4000000000 4000000000");
    expect_error(variant("huge.ckpt", t), "out of range");
    t = good;
    t.replace(sizes, t.find(' ', t.find(' ', sizes) + 1) - sizes, "100000 100");
    expect_error(variant("long.ckpt", t), "out of range");
  }
  {
    std::string t = good;
    const size_t at = t.find("rng plant_rng ") + std::string("rng plant_rng ").size();
    t.replace(at, t.find(' ', at) - at, "x12");
    expect_error(variant("rng.ckpt", t), "mt19937_64");
  }
  expect_error(variant("empty.ckpt", ""), "not a checkpoint");
  expect_error(variant("junk.ckpt", good.substr(0, good.size() - 1) + "\nmore\n"), "more after");
  expect_error((dir / "missing.ckpt").string(), "cannot read");
  expect_error(dir.string(), "is a folder");
}

// A checkpoint that parses but does not fit the run (another bank size) is
// refused with the part named, and the agent keeps every bit it had.
TEST(Checkpoint, AMismatchedPartChangesNothingInTheAgent) {
  PendulumExperimentConfig c = config_for(Algorithm::mosaic_mr);
  std::mt19937_64 rng = seed_stream(0, 2), plant_rng = seed_stream(0, 3);
  auto a = make_pendulum_agent(c.agent, modules().reward, modules().forward, rng);
  run_trials(*a, c, plant_rng, 1);
  Checkpoint before;
  a->save_learned(before);
  // The arbiter part and the RL part are fine; one forward module's W has the wrong shape.
  Checkpoint bad = before;
  bad.source = "bad.ckpt";
  bad.put_matrix("agent.forward.3.W", Eigen::MatrixXd::Zero(1, 1));
  bad.put_matrix("agent.arbiter.counts", before.matrix("agent.arbiter.counts") * 2.0);
  try {
    a->restore_learned(bad);
    ADD_FAILURE() << "a mismatched checkpoint was loaded";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.ckpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("agent.forward"), std::string::npos) << e.what();
  }
  Checkpoint after;
  a->save_learned(after);
  expect_same(before, after);
  // RL weights of the wrong count: the value modules refuse before changing one.
  Checkpoint fewer = before;
  fewer.source = "fewer.ckpt";
  fewer.put_integer("agent.rl.modules", 3);
  fewer.put_matrix("agent.arbiter.counts", before.matrix("agent.arbiter.counts") * 2.0);
  EXPECT_THROW(a->restore_learned(fewer), CheckpointError);
  Checkpoint after2;
  a->save_learned(after2);
  expect_same(before, after2);
}
