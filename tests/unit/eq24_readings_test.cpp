// The readings of Eq 24 as options (ResponsibilityParams::low_pass,
// alpha_per_step; ArbiterParams::prior_power) and their YAML keys: each
// reading computes what its name says, and the defaults are the equation as
// written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "../support/scratch.hpp"
#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/responsibility.hpp"
#include "pendulum_config.hpp"

using namespace mosaic;

namespace {

Eigen::VectorXd low_passed(const ResponsibilityParams& p) {
  ResponsibilitySignal s(2, p);
  Eigen::VectorXd a(2), b(2);
  a << 1.0, 2.0;
  b << 0.5, 0.25;
  s.observe(a, Eigen::VectorXd());
  s.observe(b, Eigen::VectorXd());
  return s.low_passed_error();
}

}  // namespace

TEST(Eq24Readings, LeakySumNormalisedLowPassAndPerStepAlpha) {
  ResponsibilityParams p{1.0, 0.9, 0.05};
  const double per_second = std::pow(0.9, 0.05);
  // As written (the default): E = e^2 + alpha^dt E.
  Eigen::VectorXd E = low_passed(p);
  EXPECT_NEAR(E[0], 0.5 + per_second * 1.0, 1e-12);
  EXPECT_NEAR(E[1], 0.25 + per_second * 2.0, 1e-12);
  // Normalised: E = (1 - a) e^2 + a E.
  p.low_pass = ResponsibilityParams::LowPass::normalised;
  E = low_passed(p);
  EXPECT_NEAR(E[0], (1 - per_second) * 0.5 + per_second * (1 - per_second) * 1.0, 1e-12);
  // alpha per step: a = alpha.
  p.low_pass = ResponsibilityParams::LowPass::leaky_sum;
  p.alpha_per_step = true;
  E = low_passed(p);
  EXPECT_NEAR(E[1], 0.25 + 0.9 * 2.0, 1e-12);
  // Both.
  p.low_pass = ResponsibilityParams::LowPass::normalised;
  E = low_passed(p);
  EXPECT_NEAR(E[1], 0.1 * 0.25 + 0.9 * 0.1 * 2.0, 1e-12);
}

TEST(Eq24Readings, PriorPowerRaisesTheSelectionFrequency) {
  ArbiterParams p;
  p.rl_modules = 3;
  p.reward_modules = 2;
  p.forward_modules = 2;
  Arbiter one(p);
  p.prior_power = 10.0;
  Arbiter ten(p);
  const Eigen::Vector2d lr(0.8, 0.2), lf(0.3, 0.7);
  const Eigen::Vector3d d(0.5, -0.1, 0.3);
  one.observe(d, lr, lf);
  ten.observe(d, lr, lf);  // same counts: the first step's prior is uniform under any power
  const Eigen::VectorXd freq = one.selection_frequency(lr, lf);
  const Eigen::VectorXd p1 = one.prior(lr, lf), p10 = ten.prior(lr, lf);
  // prior ∝ frequency^power x the same temporal factor: the ratio to power 1 is frequency^9.
  Eigen::Vector3d ratio = p10.array() / p1.array(), want = freq.array().pow(9.0);
  ratio /= ratio.sum();
  want /= want.sum();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(ratio[k], want[k], 1e-12);
  EXPECT_GT((p10 - p1).cwiseAbs().maxCoeff(), 1e-6) << "the power must change the prior";
}

TEST(Eq24Readings, YamlKeysDefaultToTheEquationAndABadValueIsNamed) {
  const auto dir = mosaic::test::scratch(std::filesystem::temp_directory_path() / ("eq24_" + std::to_string(::getpid())));
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& arbiter) {
    const auto path = dir / name;
    std::ofstream(path) << "task: pendulum\narbiter:\n  variance: 0.15\n" << arbiter;
    return path.string();
  };
  const auto def = load_pendulum_config(write("default.yaml", ""));
  EXPECT_EQ(def.agent.arbiter.responsibility.low_pass, ResponsibilityParams::LowPass::leaky_sum);
  EXPECT_FALSE(def.agent.arbiter.responsibility.alpha_per_step);
  EXPECT_EQ(def.agent.arbiter.prior_power, 1.0);
  EXPECT_EQ(def.forward.bank.episode_groups, 2);
  const auto set = load_pendulum_config(
      write("set.yaml", "  low_pass: normalised\n  alpha_per_step: true\n  prior_power: 10\n"));
  EXPECT_EQ(set.agent.arbiter.responsibility.low_pass, ResponsibilityParams::LowPass::normalised);
  EXPECT_TRUE(set.agent.arbiter.responsibility.alpha_per_step);
  EXPECT_EQ(set.agent.arbiter.prior_power, 10.0);
  const std::string bad = write("bad.yaml", "  low_pass: sideways\n");
  try {
    load_pendulum_config(bad);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":4:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("leaky_sum or normalised"), std::string::npos) << e.what();
  }
  const std::string groups = dir / "groups.yaml";
  std::ofstream(groups) << "task: pendulum\nforward_modules:\n  count: 4\n  episode_groups: 3\n";
  EXPECT_THROW(load_pendulum_config(groups), ConfigError);
  std::filesystem::remove_all(dir);
}
