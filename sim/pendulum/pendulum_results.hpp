// Summaries of a pendulum run (Section 3.2-3.4) and the files a run writes:
// trials.csv, blocks.csv, modules.json, summary.json.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "pendulum_experiment.hpp"

namespace mosaic {

/// cumulative reward = e1 (1 - exp(-e2 block)) + e3 (Section 3.4), least squares.
struct ExponentialFit {
  double e1 = 0, e2 = 0, e3 = 0, rmse = 0;
  bool ok = false;
};
ExponentialFit fit_learning_curve(const std::vector<double>& block, const std::vector<double>& reward);

struct SubEnvironmentSummary {
  int compare_block = 0;
  double mean = 0, std = 0;        // over seeds, of the block-mean cumulative reward at compare_block
  double best_block_mean = 0;      // max over this sub-environment's blocks of the seed-mean
  int best_block = 0;
  std::string rl_module;           // the most common per-seed top module at compare_block
  double rl_module_lambda = 0;     // mean over seeds of each seed's top lambda_c there
  std::vector<std::string> rl_module_per_seed;
  double own_module_fraction = 0;  // (seed, block > 20) pairs whose top module has mean lambda_c > 0.9
  ExponentialFit part1_fit;        // over part-1 blocks (x: block number)
};

struct RunSummary {
  std::string algorithm;
  double tau = 1.0;
  int seeds = 0, blocks = 0, trials_per_block = 0;
  std::map<std::string, SubEnvironmentSummary> sub_environments;  // by name
  int rl_modules_used = 0;                  // median over seeds
  std::vector<int> rl_modules_used_per_seed;
  int seeds_with_distinct_modules = 0;      // seeds whose four compare blocks have four different top modules
  /// Seeds whose forward modules split by dynamics (Figure 3d): under each
  /// dynamics two modules carry > 0.8 of the mean responsibility, and the
  /// two pairs differ (forward_split_by_dynamics).
  int seeds_forward_split_by_dynamics = 0;
  // Interference check (Section 3.2): mean over seeds, blue and green, end of part 1 vs start of part 3.
  std::map<std::string, std::pair<double, double>> interference;  // name -> (end part 1, start part 3)
  double wall_seconds = 0, peak_rss_mb = 0;
  long long control_steps = 0;
  double over_rotation_rate = 0;
  long long deadline_misses = 0;  // component runs: Actions that missed the plant's deadline
};

/// Mean and std over seeds of each block's mean cumulative reward, per block (1-based index).
struct BlockTable {
  std::vector<double> mean, std;               // [block]
  std::vector<std::vector<double>> lambda;     // [block][module] seed-mean lambda_c
  std::vector<std::vector<double>> td2;        // [block][module]
};

/// One seed's block means: cumulative reward, over-rotations, lambda_c and
/// squared TD error per module. Index = block number (1-based; 0 unused).
struct SeedBlock {
  double mean_reward = 0;
  int trials = 0, over_rotations = 0;
  std::vector<double> lambda, td2;
};
std::vector<SeedBlock> seed_blocks(const SeedResult& seed, int blocks, int modules);

BlockTable block_table(const std::vector<SeedResult>& seeds, const Schedule& schedule, int modules);
RunSummary summarize(const PendulumExperimentConfig& config, const Schedule& schedule,
                     const std::vector<SeedResult>& seeds);

std::string module_letter(int k);

/// Figure 3d's test on one seed's 2 x M table (row 0 F_nowind, row 1 F_wind:
/// mean forward responsibility per module): the two largest entries of each
/// row sum to more than 0.8 and the rows' top pairs share no module.
bool forward_split_by_dynamics(const Eigen::MatrixXd& mean_responsibility);

/// Writes the four files into dir, each through a temporary file renamed into
/// place, so an interrupted run leaves no partial file. Throws std::runtime_error.
void write_pendulum_outputs(const std::string& dir, const PendulumExperimentConfig& config, const Schedule& schedule,
                            const std::vector<SeedResult>& seeds, const RunSummary& summary);

/// The paper's numbers (Sections 3.2-3.4).
struct PaperValue {
  double mean, std;
};
/// Section 3.3's numbers for `algorithm` at time constant tau [s] by sub-environment
/// (launch_scripts/paper_numbers.yaml); empty where the paper has none.
const std::map<std::string, PaperValue>& paper_table(const std::string& algorithm, double tau);
const std::map<std::string, double>& paper_learning_speed(double tau);

}  // namespace mosaic
