// The mosaic_pendulum command line: bad input gets a one-line error naming
// the problem (file:line for YAML), exit status 2, and nothing half-written;
// a good run writes its four files, identically for the same seed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Result {
  int status;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mosaic-cli-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Result run(const std::string& args, const std::string& bin = MOSAIC_PENDULUM_BIN) {
    const std::string cmd = bin + " " + args + " >" + (dir_ / "stdout").string() + " 2>" +
                            (dir_ / "stderr").string() + " </dev/null";
    const int raw = std::system(cmd.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(dir_ / "stdout"), slurp(dir_ / "stderr")};
  }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  static int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

  fs::path dir_;
};

}  // namespace

TEST_F(Cli, UnknownOptionIsAnErrorWithStatus2) {
  const auto r = run("--sedes 3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown option '--sedes'"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1);
}

TEST_F(Cli, ZeroSeedsIsRejected) {
  const auto r = run("--seeds 0 --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--seeds"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Cli, MalformedNumbersAreRejected) {
  EXPECT_EQ(run("--tau -1").status, 2);
  EXPECT_EQ(run("--tau abc").status, 2);
  EXPECT_EQ(run("--jobs 1x").status, 2);
  EXPECT_EQ(run("--algorithm sarsa").status, 2);
  EXPECT_EQ(run("--out").status, 2);
}

TEST_F(Cli, YamlWrongTypeNamesFileAndLine) {
  const auto cfg = write("bad.yaml", "task: pendulum\nplant:\n  mass: heavy\n");
  const auto r = run("--config " + cfg.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(cfg.string() + ":3: plant.mass: expected a finite number"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Cli, YamlUnknownKeyNamesFileAndLine) {
  const auto cfg = write("bad.yaml", "task: pendulum\narbiter:\n  variance: 0.15\n  alhpa: 0.9\n");
  const auto r = run("--config " + cfg.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(cfg.string() + ":4: unknown key 'arbiter.alhpa'"), std::string::npos) << r.err;
}

TEST_F(Cli, YamlNonPositiveVarianceIsRejected) {
  const auto cfg = write("bad.yaml", "task: pendulum\nreward_modules: {variance: 0}\n");
  const auto r = run("--config " + cfg.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(":2: reward_modules.variance: must be > 0"), std::string::npos) << r.err;
}

TEST_F(Cli, YamlSyntaxErrorNamesTheLine) {
  const auto cfg = write("bad.yaml", "task: pendulum\nplant: [1, 2\n");
  const auto r = run("--config " + cfg.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(cfg.string() + ":"), std::string::npos) << r.err;
}

TEST_F(Cli, AFolderGivenAsTheConfigIsNamedInOneLine) {
  // It used to abort on an uncaught std::ios_base::failure.
  const auto r = run("--config " + dir_.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(dir_.string() + ": is a folder, not a YAML file"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1);
}

TEST_F(Cli, UnwritableOutputFolderIsRejectedBeforeAnyWork) {
  write("plainfile", "x");
  const auto r = run("--quick --seeds 1 --out " + (dir_ / "plainfile" / "sub").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

TEST_F(Cli, NonFiniteStateFailsTheRunNamingTheStepAndWritesNothing) {
  const auto cfg = write("nan.yaml", "task: pendulum\nplant: {mass: 1.0e-300}\n");
  const fs::path out = dir_ / "out";
  const auto r = run("--config " + cfg.string() + " --quick --seeds 1 --jobs 1 --out " + out.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("step"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not finite"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(out)) << "the run left files behind";
}

TEST_F(Cli, QuickRunWritesItsFilesAndTheSameSeedGivesTheSameTrials) {
  const fs::path a = dir_ / "a", b = dir_ / "b";
  const auto ra = run("--quick --seeds 2 --jobs 2 --out " + a.string());
  ASSERT_EQ(ra.status, 0) << ra.err;
  const auto rb = run("--quick --seeds 2 --jobs 1 --out " + b.string());
  ASSERT_EQ(rb.status, 0) << rb.err;
  for (const char* f : {"trials.csv", "blocks.csv", "modules.json", "summary.json"}) EXPECT_TRUE(fs::exists(a / f)) << f;
  EXPECT_EQ(slurp(a / "trials.csv"), slurp(b / "trials.csv"));
  const std::string summary = slurp(a / "summary.json");
  for (const char* key : {"\"task\": \"pendulum\"", "\"algorithm\": \"mosaic-mr\"", "\"compare_block\"", "\"rl_modules_used\"",
                          "\"wall_seconds\"", "\"control_steps\"", "\"peak_rss_mb\"", "\"best_block_mean\"", "\"rl_module\""})
    EXPECT_NE(summary.find(key), std::string::npos) << key;
  EXPECT_NE(ra.out.find("paper"), std::string::npos);
  // No temporary files are left in the folder.
  for (const auto& e : fs::directory_iterator(a)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
}

// mosaic_walker (`mosaic run walker`): the same rules.
TEST_F(Cli, WalkerBadInputIsStatus2WithOneLine) {
  auto r = run("--seeds 0 --out " + (dir_ / "out").string(), MOSAIC_WALKER_BIN);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--seeds"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  const auto cfg = write("w.yaml", "task: walker\nplant:\n  leg_mass: 0.5\n  slope_deg: 45\n");
  r = run("--config " + cfg.string() + " --out " + (dir_ / "out").string(), MOSAIC_WALKER_BIN);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(cfg.string() + ":4: plant.slope_deg: must lie in (-30, 30) deg"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  const auto other = write("p.yaml", "task: pendulum\n");
  r = run("--config " + other.string(), MOSAIC_WALKER_BIN);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("expected 'walker'"), std::string::npos) << r.err;
  const auto starts = write("s.yaml", "task: walker\ntask_params:\n  start_distribution: sideways\n");
  r = run("--config " + starts.string() + " --out " + (dir_ / "out").string(), MOSAIC_WALKER_BIN);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(starts.string() + ":3: task_params.start_distribution: must be feasible or shipped"), std::string::npos)
      << r.err;
  EXPECT_EQ(lines(r.err), 1);
  const auto rule = write("t.yaml", "task: walker\nrl_modules:\n  tau_rule: fastest\n");
  r = run("--config " + rule.string() + " --out " + (dir_ / "out").string(), MOSAIC_WALKER_BIN);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(rule.string() + ":3: rl_modules.tau_rule: must be shared or unstable_rate"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Cli, WalkerWritesItsFourFilesAndTheSummaryKeys) {
  const fs::path out = dir_ / "out";
  const auto r = run("--config " + std::string(MOSAIC_SOURCE_DIR) + "/launch_scripts/walker.yaml --quick --seeds 2 "
                     "--trials 2 --jobs 2 --out " + out.string(), MOSAIC_WALKER_BIN);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"trials.csv", "trajectory.csv", "modules.json", "summary.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const std::string summary = slurp(out / "summary.json");
  for (const char* key : {"\"task\": \"walker\"", "\"seeds\": 2", "\"trials\": 4", "\"mean_steps\"", "\"min_steps\"",
                          "\"falls\"", "\"rl_modules_used_95\"", "\"stride_cv\"", "\"start_distribution\": \"feasible\"",
                          "\"trial_starts_feasible_fraction\": 1", "\"shipped_starts_feasible_fraction\"", "\"tau_rule\": \"shared\""})
    EXPECT_NE(summary.find(key), std::string::npos) << key << " in " << summary;
  EXPECT_EQ(lines(slurp(out / "trials.csv")), 5);  // header + 2 seeds x 2 trials
  for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().filename().string().rfind('.', 0), std::string::npos);
}

// The control experiment behind README "Section 4": the posture regulator of
// Eqs 35-36, as LQR from the plant's own equations linearised upright, walks
// only where the discount 1/tau is about twice the stance leg's falling rate
// (12.4 1/s for the shipped plant: 1/(2 tau) = 11.9 at tau = 0.042); at
// tau = 0.05 (1/(2 tau) = 10) and when linearised at the goal posture it falls.
TEST_F(Cli, WalkerOracleWalksOnlyWhereTheDiscountMatchesTheStanceFall) {
  auto trials = [&](const std::string& at, const std::string& tau) {
    const fs::path out = dir_ / ("oracle-" + at + "-" + tau);
    const auto r = run("--config " + std::string(MOSAIC_SOURCE_DIR) + "/launch_scripts/walker.yaml --seeds 2 --trials 10 "
                       "--oracle --oracle-at " + at + " --tau " + tau + " --out " + out.string(), MOSAIC_WALKER_BIN);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(slurp(out / "summary.json").find("\"controller\": \"oracle-lqr-" + at + "\""), std::string::npos);
    // trials.csv: seed,trial,steps,seconds,fell,stride_mean,stride_cv,...
    std::istringstream csv(slurp(out / "trials.csv"));
    std::string row;
    std::getline(csv, row);
    int walked = 0;  // trials of the full 10 s with at least 20 steps and a periodic stride
    while (std::getline(csv, row)) {
      std::vector<std::string> f;
      std::stringstream ss(row);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      if (std::stoi(f[2]) >= 20 && f[4] == "0" && std::stod(f[6]) < 0.05) ++walked;
    }
    return walked;
  };
  EXPECT_GE(trials("upright", "0.042"), 3);
  EXPECT_EQ(trials("upright", "0.05"), 0);
  EXPECT_EQ(trials("goal", "0.042"), 0);
  const auto r = run("--oracle --oracle-at sideways", MOSAIC_WALKER_BIN);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--oracle-at"), std::string::npos) << r.err;
  for (const char* bad : {"--start-distribution uniform", "--tau-rule fastest"}) {
    const auto b = run(bad, MOSAIC_WALKER_BIN);
    EXPECT_EQ(b.status, 2) << bad;
    EXPECT_NE(b.err.find(std::string(bad).substr(0, std::string(bad).find(' '))), std::string::npos) << b.err;
  }
}

TEST_F(Cli, CountsInTheConfigHaveStatedUpperBounds) {
  // rl_modules.count: 2000000000 grew the process to 23.5 GB before the
  // kernel ended it; ngnet.theta_centres: 100000 ended in bad_alloc.
  std::ifstream in(std::string(MOSAIC_SOURCE_DIR) + "/launch_scripts/pendulum.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find("rl_modules:");
  ASSERT_NE(at, std::string::npos);
  const size_t count = text.find("count: 4", at);
  ASSERT_NE(count, std::string::npos);
  std::string big = text;
  big.replace(count, 8, "count: 2000000000");
  const auto r = run("--quick --seeds 1 --config " + write("big.yaml", big).string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("rl_modules.count: must lie in [1, 256], got 2000000000"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}
