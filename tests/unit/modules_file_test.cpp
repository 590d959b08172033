// Pretrained modules as an artefact (components/task/modules_file.hpp): a
// file round-trips a bank bit for bit; a file that does not fit the run is an
// error naming the file and the mismatch, and leaves the bank as it was.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "../support/scratch.hpp"
#include "mosaic/task/modules_file.hpp"
#include "pendulum_experiment.hpp"

using namespace mosaic;
namespace fs = std::filesystem;

namespace {

const PretrainedModules& modules() {
  static const PretrainedModules m = [] {
    PendulumExperimentConfig c;
    std::mt19937_64 rng = seed_stream(0, 1);
    return pretrain_pendulum_modules(c, c.quick_pretraining, rng);
  }();
  return m;
}

fs::path temp_file(const std::string& name) {
  const fs::path dir = mosaic::test::scratch(fs::temp_directory_path() / ("mosaic-modules-test-" + std::to_string(::getpid())));
  fs::create_directories(dir);
  return dir / name;
}

void expect_same_state(const LocalModelBank& a, const LocalModelBank& b) {
  ASSERT_EQ(a.modules(), b.modules());
  for (int m = 0; m < a.modules(); ++m) {
    const auto sa = a.module_state(m), sb = b.module_state(m);
    EXPECT_EQ(sa.centre, sb.centre);
    EXPECT_EQ(sa.covariance, sb.covariance);
    EXPECT_EQ(sa.W, sb.W);
    EXPECT_EQ(sa.Szz, sb.Szz);
    EXPECT_EQ(sa.Syz, sb.Syz);
  }
}

std::string error_of(const std::string& path, const ModulesHeader& h, LocalModelBank& bank) {
  try {
    read_modules_file(path, h, {{"forward", &bank}});
  } catch (const ModulesFileError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ModulesFile, RoundTripsABankBitForBitAndItsPredictionsWithIt) {
  const PretrainedModules& m = modules();
  const std::string path = temp_file("roundtrip.modules").string();
  const ModulesHeader h{"pendulum", "0123456789abcdef", 0};
  write_modules_file(path, h, {{"reward", &m.reward.bank()}, {"forward", &m.forward.bank()}},
                     {{"table", m.forward_responsibility}});
  PendulumExperimentConfig c;
  RewardModuleBank reward(pendulum_state_space(), 1, c.reward);
  ForwardModuleBank forward(pendulum_state_space(), 1, c.forward);
  const auto extras = read_modules_file(path, h, {{"reward", &reward.bank_for_test()}, {"forward", &forward.bank_for_test()}});
  expect_same_state(reward.bank(), m.reward.bank());
  expect_same_state(forward.bank(), m.forward.bank());
  EXPECT_EQ(extras.at("table"), m.forward_responsibility);
  // Same numbers on-line (Eq 10 learning included): the statistics came back too.
  ForwardModuleBank original = m.forward;
  const Eigen::Vector2d x(0.3, -1.0), xdot(-1.0, 2.5);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 2.0);
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(forward.observe(x, u, xdot), original.observe(x, u, xdot));
    EXPECT_EQ(forward.prediction(), original.prediction());
  }
}

TEST(ModulesFile, AFileThatDoesNotFitTheRunIsNamedAndLoadsNothing) {
  const PretrainedModules& m = modules();
  const std::string path = temp_file("mismatch.modules").string();
  const ModulesHeader h{"pendulum", "00000000000000aa", 3};
  write_modules_file(path, h, {{"forward", &m.forward.bank()}}, {});
  PendulumExperimentConfig c;
  ForwardModuleBank forward(pendulum_state_space(), 1, c.forward);
  const LocalModelBank before = forward.bank();
  std::string e = error_of(path, {"pendulum", "00000000000000aa", 4}, forward.bank_for_test());
  EXPECT_NE(e.find(path + ":4: modules of seed 3, this run needs seed 4"), std::string::npos) << e;
  e = error_of(path, {"pendulum", "00000000000000bb", 3}, forward.bank_for_test());
  EXPECT_NE(e.find("content key 00000000000000aa, this run's is 00000000000000bb"), std::string::npos) << e;
  e = error_of(path, {"walker", "00000000000000aa", 3}, forward.bank_for_test());
  EXPECT_NE(e.find("modules of task 'pendulum', this run is task 'walker'"), std::string::npos) << e;
  // A bank of another size.
  ForwardModuleBankParams p = c.forward;
  p.bank.modules = 3;
  p.bank.episode_groups = 0;  // 2 groups do not divide 3 modules
  ForwardModuleBank three(pendulum_state_space(), 1, p);
  e = error_of(path, h, three.bank_for_test());
  EXPECT_NE(e.find("bank 'forward' has 4 modules, this run's has 3"), std::string::npos) << e;
  // Cut short, and a value that is not finite: errors with the line, the bank untouched.
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(path) << text.substr(0, text.rfind("end"));
  e = error_of(path, h, forward.bank_for_test());
  EXPECT_NE(e.find("ends without 'end'"), std::string::npos) << e;
  std::string bad = text;
  const size_t at = bad.find(" W 2 4 ") + 7;  // forward W: 2 outputs x [1, theta, theta_dot, T]
  bad.replace(at, bad.find(' ', at) - at, "inf");
  std::ofstream(path) << bad;
  e = error_of(path, h, forward.bank_for_test());
  EXPECT_NE(e.find("W: a value is not finite"), std::string::npos) << e;
  expect_same_state(forward.bank(), before);
  std::ofstream(path) << "not a modules file\n";
  e = error_of(path, h, forward.bank_for_test());
  EXPECT_NE(e.find(path + ":1: not a modules file"), std::string::npos) << e;
  EXPECT_NE(error_of(path + ".missing", h, forward.bank_for_test()).find("cannot read the pretrained modules"), std::string::npos);
}

TEST(ModulesFile, ContentKeyFollowsTheFileBytesTheAmountsAndTheSeed) {
  const fs::path a = temp_file("a.yaml"), b = temp_file("b.yaml");
  std::ofstream(a) << "task: pendulum\n";
  std::ofstream(b) << "task: pendulum\n";
  EXPECT_EQ(modules_key("pendulum", a, "x", 1), modules_key("pendulum", b, "x", 1)) << "same bytes, same key";
  std::ofstream(b) << "task: pendulum\nseeds: 2\n";
  EXPECT_NE(modules_key("pendulum", a, "x", 1), modules_key("pendulum", b, "x", 1));
  EXPECT_NE(modules_key("pendulum", a, "x", 1), modules_key("pendulum", a, "y", 1));
  EXPECT_NE(modules_key("pendulum", a, "x", 1), modules_key("pendulum", a, "x", 2));
  EXPECT_THROW(modules_key("pendulum", temp_file("none.yaml"), "x", 1), ModulesFileError);
}

TEST(ModulesFile, WhenRequiredAMissingFileIsAnErrorNamingIt) {
  const std::string path = temp_file("required.modules").string();
  std::filesystem::remove(path);
  bool made = false;
  ::setenv("MOSAIC_MODULES", "require", 1);
  std::string e;
  try {
    load_or_make(path, [] {}, [&] { made = true; }, [] {});
  } catch (const ModulesFileError& err) {
    e = err.what();
  }
  EXPECT_FALSE(made) << "no EM when the file is required";
  EXPECT_NE(e.find(path + ": no such pretrained-modules file"), std::string::npos) << e;
  ::setenv("MOSAIC_MODULES", "sometimes", 1);
  EXPECT_THROW(modules_required(), ModulesFileError);
  ::unsetenv("MOSAIC_MODULES");
  EXPECT_FALSE(load_or_make(path, [] {}, [&] { made = true; }, [&] { std::ofstream(path) << "x"; }));
  EXPECT_TRUE(made) << "by default the first process makes it";
  EXPECT_TRUE(load_or_make(path, [] {}, [] { ADD_FAILURE() << "made twice"; }, [] {}));
}
