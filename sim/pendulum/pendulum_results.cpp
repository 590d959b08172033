#include "pendulum_results.hpp"

#include "mosaic/task/experiment_io.hpp"
#include "mosaic/paper_numbers.hpp"  // generated from launch_scripts/paper_numbers.yaml

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace mosaic {

using sim::SubEnvironment;

std::string module_letter(int k) {
  std::string s;
  do {
    s.insert(s.begin(), static_cast<char>('A' + k % 26));
    k = k / 26 - 1;
  } while (k >= 0);
  return s;
}

ExponentialFit fit_learning_curve(const std::vector<double>& x, const std::vector<double>& y) {
  // For fixed e2 the model is linear in (e1, e3): solve that exactly, and
  // search e2 on a log grid, then refine by golden section around the best.
  ExponentialFit best;
  const size_t n = x.size();
  if (n < 3) return best;
  auto solve = [&](double e2, ExponentialFit& f) {
    double s_gg = 0, s_g = 0, s_1 = static_cast<double>(n), s_gy = 0, s_y = 0;
    for (size_t i = 0; i < n; ++i) {
      const double g = 1.0 - std::exp(-e2 * x[i]);
      s_gg += g * g;
      s_g += g;
      s_gy += g * y[i];
      s_y += y[i];
    }
    const double det = s_gg * s_1 - s_g * s_g;
    if (std::abs(det) < 1e-12) return std::numeric_limits<double>::infinity();
    f.e1 = (s_gy * s_1 - s_g * s_y) / det;
    f.e3 = (s_gg * s_y - s_g * s_gy) / det;
    f.e2 = e2;
    double sse = 0;
    for (size_t i = 0; i < n; ++i) {
      const double r = y[i] - (f.e1 * (1.0 - std::exp(-e2 * x[i])) + f.e3);
      sse += r * r;
    }
    f.rmse = std::sqrt(sse / static_cast<double>(n));
    return sse;
  };
  double best_sse = std::numeric_limits<double>::infinity();
  double best_log = 0;
  for (int i = 0; i <= 400; ++i) {
    const double l = std::log(1e-4) + (std::log(10.0) - std::log(1e-4)) * i / 400.0;
    ExponentialFit f;
    const double sse = solve(std::exp(l), f);
    if (sse < best_sse) {
      best_sse = sse;
      best = f;
      best_log = l;
    }
  }
  const double step = (std::log(10.0) - std::log(1e-4)) / 400.0;
  double a = best_log - step, b = best_log + step;
  const double phi = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int it = 0; it < 60; ++it) {
    const double c1 = b - phi * (b - a), c2 = a + phi * (b - a);
    ExponentialFit f1, f2;
    if (solve(std::exp(c1), f1) < solve(std::exp(c2), f2)) b = c2; else a = c1;
  }
  ExponentialFit f;
  if (solve(std::exp(0.5 * (a + b)), f) <= best_sse) best = f;
  best.ok = std::isfinite(best_sse);
  return best;
}

std::vector<SeedBlock> seed_blocks(const SeedResult& seed, int blocks, int K) {
  std::vector<SeedBlock> out(blocks + 1);
  for (auto& b : out) {
    b.lambda.assign(K, 0.0);
    b.td2.assign(K, 0.0);
  }
  for (const auto& tr : seed.trials) {
    SeedBlock& b = out.at(tr.block);
    b.mean_reward += tr.cumulative_reward;
    ++b.trials;
    b.over_rotations += tr.over_rotated;
    for (int k = 0; k < K; ++k) {
      b.lambda[k] += tr.mean_lambda_c[k];
      b.td2[k] += tr.mean_td2[k];
    }
  }
  for (auto& b : out) {
    const double n = std::max(1, b.trials);
    b.mean_reward /= n;
    for (int k = 0; k < K; ++k) {
      b.lambda[k] /= n;
      b.td2[k] /= n;
    }
  }
  return out;
}

BlockTable block_table(const std::vector<SeedResult>& seeds, const Schedule& schedule, int K) {
  const int B = schedule.blocks();
  BlockTable t;
  t.mean.assign(B + 1, 0.0);
  t.std.assign(B + 1, 0.0);
  t.lambda.assign(B + 1, std::vector<double>(K, 0.0));
  t.td2.assign(B + 1, std::vector<double>(K, 0.0));
  std::vector<std::vector<double>> per_seed(B + 1);
  for (const auto& s : seeds) {
    const auto blocks = seed_blocks(s, B, K);
    for (int b = 1; b <= B; ++b) {
      per_seed[b].push_back(blocks[b].mean_reward);
      for (int k = 0; k < K; ++k) {
        t.lambda[b][k] += blocks[b].lambda[k] / static_cast<double>(seeds.size());
        t.td2[b][k] += blocks[b].td2[k] / static_cast<double>(seeds.size());
      }
    }
  }
  for (int b = 1; b <= B; ++b) {
    const MeanStd ms = mean_and_sample_std(per_seed[b]);  // sample std over seeds
    t.mean[b] = ms.mean;
    t.std[b] = ms.std;
  }
  return t;
}

namespace {

int argmax(const std::vector<double>& v) { return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin()); }

}  // namespace

RunSummary summarize(const PendulumExperimentConfig& c, const Schedule& schedule, const std::vector<SeedResult>& seeds) {
  RunSummary s;
  s.algorithm = name(c.agent.algorithm);
  s.tau = c.agent.rl.tau;
  s.seeds = static_cast<int>(seeds.size());
  s.blocks = schedule.blocks();
  s.trials_per_block = schedule.trials_per_block;
  const int K = seeds.empty() ? 0 : static_cast<int>(seeds.front().trials.front().mean_lambda_c.size());
  const BlockTable t = block_table(seeds, schedule, K);
  long long over = 0, trials = 0;
  for (const auto& sd : seeds) {
    s.control_steps += sd.control_steps;
    for (const auto& tr : sd.trials) {
      over += tr.over_rotated;
      ++trials;
    }
  }
  s.over_rotation_rate = trials ? static_cast<double>(over) / trials : 0.0;

  // Per-seed per-block lambda, once.
  std::vector<std::vector<std::vector<double>>> lam(seeds.size(), std::vector<std::vector<double>>(s.blocks + 1));
  for (size_t i = 0; i < seeds.size(); ++i) {
    const auto blocks = seed_blocks(seeds[i], s.blocks, K);
    for (int b = 1; b <= s.blocks; ++b) lam[i][b] = blocks[b].lambda;
  }

  std::vector<std::vector<int>> top_at_compare(seeds.size());
  for (int e = 0; e < sim::kSubEnvironments; ++e) {
    const auto env = static_cast<SubEnvironment>(e);
    SubEnvironmentSummary es;
    es.compare_block = schedule.compare_block(env);
    es.mean = t.mean[es.compare_block];
    es.std = t.std[es.compare_block];
    es.best_block_mean = -std::numeric_limits<double>::infinity();
    std::vector<double> fx, fy;
    int own = 0, own_total = 0;
    for (int b = 1; b <= s.blocks; ++b) {
      if (schedule.at(b) != env) continue;
      if (t.mean[b] > es.best_block_mean) {
        es.best_block_mean = t.mean[b];
        es.best_block = b;
      }
      if (b <= schedule.part1_blocks) {
        fx.push_back(b);
        fy.push_back(t.mean[b]);
      }
      if (b > schedule.part1_blocks / 2)
        for (size_t i = 0; i < seeds.size(); ++i) {
          own += *std::max_element(lam[i][b].begin(), lam[i][b].end()) > 0.9;
          ++own_total;
        }
    }
    es.own_module_fraction = own_total ? static_cast<double>(own) / own_total : 0.0;
    es.part1_fit = fit_learning_curve(fx, fy);
    // Module labels are arbitrary per seed: report each seed's top module at
    // the comparison block, the most common one, and the mean of the seeds' top lambda_c.
    std::map<std::string, int> votes;
    for (size_t i = 0; i < seeds.size(); ++i) {
      const int k = argmax(lam[i][es.compare_block]);
      es.rl_module_per_seed.push_back(module_letter(k));
      ++votes[module_letter(k)];
      es.rl_module_lambda += lam[i][es.compare_block][k] / static_cast<double>(seeds.size());
      top_at_compare[i].push_back(k);
    }
    for (const auto& [letter, n] : votes)
      if (es.rl_module.empty() || n > votes[es.rl_module]) es.rl_module = letter;
    s.sub_environments[sim::name(env)] = es;
  }
  for (size_t i = 0; i < seeds.size(); ++i) {
    int used = 0;
    for (int k = 0; k < K; ++k) {
      bool u = false;
      for (int e = 0; e < sim::kSubEnvironments; ++e)
        u = u || lam[i][schedule.compare_block(static_cast<SubEnvironment>(e))][k] >= 0.1;
      used += u;
    }
    s.rl_modules_used_per_seed.push_back(used);
    auto v = top_at_compare[i];
    std::sort(v.begin(), v.end());
    s.seeds_with_distinct_modules += std::unique(v.begin(), v.end()) == v.end();
    s.seeds_forward_split_by_dynamics += forward_split_by_dynamics(seeds[i].modules.forward_responsibility);
  }
  if (!s.rl_modules_used_per_seed.empty()) {
    auto v = s.rl_modules_used_per_seed;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    s.rl_modules_used = v[v.size() / 2];
  }
  // Interference (Section 3.2): blue and green, last block of part 1 vs first of part 3.
  for (auto env : {SubEnvironment::blue, SubEnvironment::green}) {
    int end1 = 0, start3 = 0;
    for (int b = 1; b <= schedule.part1_blocks; ++b)
      if (schedule.at(b) == env) end1 = b;
    for (int b = schedule.blocks(); b > schedule.part1_blocks + schedule.part2_blocks; --b)
      if (schedule.at(b) == env) start3 = b;
    s.interference[sim::name(env)] = {t.mean[end1], t.mean[start3]};
  }
  s.peak_rss_mb = peak_rss_mb();
  return s;
}

namespace {

const char* const kRoman[] = {"I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X"};

/// Figure 3's curves over theta in [-pi, pi] at theta_dot = 0, T = 0, no noise:
/// the true reward functions R_l, R_r (Eq 30) and angular accelerations of
/// F_nowind, F_wind (Eq 32), each module's prediction (Eqs 33, 34) and its
/// spatial responsibility P(j | theta) from Eq 6 alone, normalised over modules.
std::string figure3_curves(const PendulumExperimentConfig& c, const PretrainedModules& m) {
  constexpr int kPoints = 181;
  const sim::Pendulum plant(c.plant);
  Eigen::VectorXd theta(kPoints);
  Eigen::MatrixXd truth(4, kPoints);
  const LocalModelBank& rb = m.reward.bank();
  const LocalModelBank& fb = m.forward.bank();
  Eigen::MatrixXd r_hat(rb.modules(), kPoints), r_prior(rb.modules(), kPoints);
  Eigen::MatrixXd f_hat(fb.modules(), kPoints), f_prior(fb.modules(), kPoints);
  Eigen::MatrixXd ry(rb.output_dim(), rb.modules()), fy(fb.output_dim(), fb.modules());
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  const auto spatial = [](const LocalModelBank& b, const Eigen::Vector2d& x, Eigen::Ref<Eigen::VectorXd> out) {
    Eigen::VectorXd lp(b.modules());
    for (int j = 0; j < b.modules(); ++j) lp[j] = b.spatial(j).log_density(x);
    const double top = lp.maxCoeff();
    out = (lp.array() - top).exp().matrix();
    out /= out.sum();
  };
  for (int i = 0; i < kPoints; ++i) {
    const double th = -std::numbers::pi + 2.0 * std::numbers::pi * i / (kPoints - 1);
    theta[i] = th;
    const Eigen::Vector2d x(th, 0.0);
    truth(0, i) = sim::pendulum_reward(c.task, SubEnvironment::purple, x, 0.0);  // R_l
    truth(1, i) = sim::pendulum_reward(c.task, SubEnvironment::cyan, x, 0.0);    // R_r
    truth(2, i) = plant.angular_acceleration(x, 0.0, 0.0, 0.0);                  // F_nowind
    truth(3, i) = plant.angular_acceleration(x, 0.0, c.plant.wind, 0.0);         // F_wind
    rb.predict(x, u, ry);
    fb.predict(x, u, fy);
    r_hat.col(i) = ry.row(0).transpose();
    f_hat.col(i) = fy.row(1).transpose();  // theta_ddot
    spatial(rb, x, r_prior.col(i));
    spatial(fb, x, f_prior.col(i));
  }
  return "{\"theta\": " + json_vector(theta) + ", \"R_l\": " + json_vector(truth.row(0).transpose()) +
         ", \"R_r\": " + json_vector(truth.row(1).transpose()) + ", \"F_nowind\": " + json_vector(truth.row(2).transpose()) +
         ", \"F_wind\": " + json_vector(truth.row(3).transpose()) + ",\n    \"reward_modules\": " + json_matrix(r_hat) +
         ",\n    \"reward_spatial\": " + json_matrix(r_prior) + ",\n    \"forward_theta_ddot\": " + json_matrix(f_hat) +
         ",\n    \"forward_spatial\": " + json_matrix(f_prior) + "}";
}

}  // namespace

bool forward_split_by_dynamics(const Eigen::MatrixXd& mean) {
  if (mean.rows() != 2 || mean.cols() < 4) return false;
  int top[2][2];
  for (int d = 0; d < 2; ++d) {
    std::vector<int> order(static_cast<size_t>(mean.cols()));
    for (int i = 0; i < mean.cols(); ++i) order[static_cast<size_t>(i)] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return mean(d, a) > mean(d, b); });
    top[d][0] = order[0];
    top[d][1] = order[1];
    if (!(mean(d, order[0]) + mean(d, order[1]) > 0.8 * mean.row(d).sum())) return false;
  }
  for (int a : top[0])
    for (int b : top[1])
      if (a == b) return false;
  return true;
}

void write_pendulum_outputs(const std::string& dir_name, const PendulumExperimentConfig& c, const Schedule& schedule,
                            const std::vector<SeedResult>& seeds, const RunSummary& s) {
  const std::filesystem::path dir(dir_name);
  std::filesystem::create_directories(dir);
  const int K = seeds.empty() ? 0 : static_cast<int>(seeds.front().trials.front().mean_lambda_c.size());

  AtomicFile trials(dir / "trials.csv");
  {
    auto& o = trials.out();
    o << "seed,block,trial,sub_environment,cumulative_reward,over_rotated,steps";
    for (int k = 0; k < K; ++k) o << ",lambda_c_" << module_letter(k);
    for (int k = 0; k < K; ++k) o << ",td2_" << module_letter(k);
    o << '\n';
    for (const auto& sd : seeds)
      for (const auto& tr : sd.trials) {
        o << tr.seed << ',' << tr.block << ',' << tr.trial << ',' << sim::name(tr.sub_environment) << ','
          << tr.cumulative_reward << ',' << (tr.over_rotated ? 1 : 0) << ',' << tr.steps;
        for (double v : tr.mean_lambda_c) o << ',' << v;
        for (double v : tr.mean_td2) o << ',' << v;
        o << '\n';
      }
  }
  AtomicFile blocks(dir / "blocks.csv");
  {
    auto& o = blocks.out();
    o << "seed,block,sub_environment,mean_cumulative_reward,over_rotations";
    for (int k = 0; k < K; ++k) o << ",lambda_c_" << module_letter(k);
    for (int k = 0; k < K; ++k) o << ",td2_" << module_letter(k);
    o << '\n';
    for (const auto& sd : seeds) {
      const auto per_block = seed_blocks(sd, schedule.blocks(), K);
      for (int b = 1; b <= schedule.blocks(); ++b) {
        const SeedBlock& blk = per_block[b];
        o << sd.seed << ',' << b << ',' << sim::name(schedule.at(b)) << ',' << blk.mean_reward << ',' << blk.over_rotations;
        for (double v : blk.lambda) o << ',' << v;
        for (double v : blk.td2) o << ',' << v;
        o << '\n';
      }
    }
  }
  AtomicFile modules(dir / "modules.json");
  {
    auto& o = modules.out();
    o << "{\"task\": \"pendulum\", \"seeds\": [\n";
    for (size_t i = 0; i < seeds.size(); ++i) {
      const auto& m = seeds[i].modules;
      o << "  {\"seed\": " << seeds[i].seed << ", \"samples\": " << m.samples
        << ", \"reward_log_evidence\": " << json_number(m.reward_log_evidence)
        << ", \"forward_log_evidence\": " << json_number(m.forward_log_evidence) << ",\n   \"reward_modules\": [";
      for (int j = 0; j < m.reward.modules(); ++j) {
        const auto r = m.reward.report(j);
        o << (j ? ", " : "") << "\n    {\"name\": \"r_" << (j < 10 ? kRoman[j] : std::to_string(j).c_str())
          << "\", \"centre\": " << json_vector(r.centre) << ", \"covariance\": " << json_matrix(r.covariance)
          << ", \"Q\": " << json_number(r.Q) << ", \"q\": " << json_number(r.q) << ", \"vertex\": " << json_number(r.vertex)
          << ", \"W\": " << json_matrix(r.W)
          << ", \"mean_responsibility\": {\"R_l\": " << json_number(m.reward_responsibility(0, j))
          << ", \"R_r\": " << json_number(m.reward_responsibility(1, j)) << "}}";
      }
      o << "],\n   \"forward_modules\": [";
      for (int f = 0; f < m.forward.modules(); ++f) {
        const auto r = m.forward.report(f);
        o << (f ? ", " : "") << "\n    {\"name\": \"f_" << f + 1 << "\", \"centre\": " << json_vector(r.centre)
          << ", \"covariance\": " << json_matrix(r.covariance) << ", \"A\": " << json_matrix(r.A)
          << ", \"B\": " << json_matrix(r.B) << ", \"c\": " << json_vector(r.c)
          << ", \"mean_responsibility\": {\"F_nowind\": " << json_number(m.forward_responsibility(0, f))
          << ", \"F_wind\": " << json_number(m.forward_responsibility(1, f)) << "}}";
      }
      o << "],\n   \"curves\": " << figure3_curves(c, m);
      o << "}" << (i + 1 < seeds.size() ? "," : "") << "\n";
    }
    o << "]}\n";
  }
  AtomicFile summary(dir / "summary.json");
  {
    auto& o = summary.out();
    o << "{\"task\": \"pendulum\", \"algorithm\": \"" << s.algorithm << "\", \"tau\": " << json_number(s.tau)
      << ", \"seeds\": " << s.seeds << ", \"blocks\": " << s.blocks << ", \"trials_per_block\": " << s.trials_per_block
      << ",\n \"sub_environments\": {";
    bool first = true;
    for (int e = 0; e < sim::kSubEnvironments; ++e) {
      const std::string nm = sim::name(static_cast<SubEnvironment>(e));
      const auto& es = s.sub_environments.at(nm);
      o << (first ? "" : ",") << "\n  \"" << nm << "\": {\"compare_block\": " << es.compare_block
        << ", \"mean\": " << json_number(es.mean) << ", \"std\": " << json_number(es.std)
        << ", \"best_block_mean\": " << json_number(es.best_block_mean) << ", \"best_block\": " << es.best_block
        << ", \"rl_module\": \"" << es.rl_module << "\", \"rl_module_lambda\": " << json_number(es.rl_module_lambda)
        << ", \"rl_module_per_seed\": [";
      for (size_t i = 0; i < es.rl_module_per_seed.size(); ++i) o << (i ? ", " : "") << '"' << es.rl_module_per_seed[i] << '"';
      o << "], \"own_module_fraction_after_block_" << schedule.part1_blocks / 2 << "\": " << json_number(es.own_module_fraction)
        << ", \"part1_fit\": {\"e1\": " << json_number(es.part1_fit.e1) << ", \"e2\": " << json_number(es.part1_fit.e2)
        << ", \"e3\": " << json_number(es.part1_fit.e3) << ", \"rmse\": " << json_number(es.part1_fit.rmse) << "}}";
      first = false;
    }
    o << "},\n \"rl_modules_used\": " << s.rl_modules_used << ", \"rl_modules_used_per_seed\": [";
    for (size_t i = 0; i < s.rl_modules_used_per_seed.size(); ++i) o << (i ? ", " : "") << s.rl_modules_used_per_seed[i];
    o << "], \"seeds_with_distinct_modules\": " << s.seeds_with_distinct_modules
      << ", \"seeds_forward_split_by_dynamics\": " << s.seeds_forward_split_by_dynamics << ",\n \"interference\": {";
    first = true;
    for (const auto& [nm, v] : s.interference) {
      o << (first ? "" : ", ") << '"' << nm << "\": {\"end_of_part1\": " << json_number(v.first)
        << ", \"start_of_part3\": " << json_number(v.second) << "}";
      first = false;
    }
    o << "},\n \"over_rotation_rate\": " << json_number(s.over_rotation_rate)
      << ", \"deadline_misses\": " << s.deadline_misses
      << ", \"wall_seconds\": " << json_number(s.wall_seconds) << ", \"control_steps\": " << s.control_steps
      << ", \"peak_rss_mb\": " << json_number(s.peak_rss_mb) << ", \"config\": \"" << c.source << "\"}\n";
  }
  // Figure 8 (library runner only; see ValueFunctionPanel).
  bool panels = false;
  for (const auto& sd : seeds) panels = panels || !sd.value_panels.empty();
  std::unique_ptr<AtomicFile> figure8;
  if (panels) {
    figure8 = std::make_unique<AtomicFile>(dir / "figure8.json");
    auto& o = figure8->out();
    o << "{\"task\": \"pendulum\", \"tau\": " << json_number(s.tau) << ", \"seeds\": [";
    for (size_t i = 0; i < seeds.size(); ++i) {
      o << (i ? "," : "") << "\n  {\"seed\": " << seeds[i].seed << ", \"panels\": [";
      for (size_t j = 0; j < seeds[i].value_panels.size(); ++j) {
        const auto& p = seeds[i].value_panels[j];
        Eigen::MatrixXd path(static_cast<Eigen::Index>(p.trajectory.size()), 2);
        for (size_t t = 0; t < p.trajectory.size(); ++t) path.row(static_cast<Eigen::Index>(t)) = p.trajectory[t].transpose();
        o << (j ? "," : "") << "\n   {\"sub_environment\": \"" << sim::name(p.sub_environment) << "\", \"block\": " << p.block
          << ", \"module\": \"" << module_letter(p.module) << "\", \"module_lambda\": " << json_number(p.module_lambda)
          << ",\n    \"theta\": " << json_vector(Eigen::Map<const Eigen::VectorXd>(p.theta.data(), static_cast<Eigen::Index>(p.theta.size())))
          << ",\n    \"theta_dot\": " << json_vector(Eigen::Map<const Eigen::VectorXd>(p.theta_dot.data(), static_cast<Eigen::Index>(p.theta_dot.size())))
          << ",\n    \"value\": " << json_matrix(p.value) << ",\n    \"trajectory\": " << json_matrix(path) << "}";
      }
      o << "]}";
    }
    o << "\n]}\n";
  }
  trials.commit();
  blocks.commit();
  modules.commit();
  summary.commit();
  if (figure8) figure8->commit();
}

const std::map<std::string, PaperValue>& paper_table(const std::string& algorithm, double tau) {
  static const auto table = [] {
    std::map<std::string, std::map<std::string, PaperValue>> t;
    for (const auto& c : paper::comparison) t[c.algorithm][c.sub_environment] = {c.mean, c.std};
    return t;
  }();
  static const std::map<std::string, PaperValue> none;
  const auto it = table.find(algorithm);
  return it == table.end() || std::abs(tau - paper::comparison_tau) >= 1e-9 ? none : it->second;
}

const std::map<std::string, double>& paper_learning_speed(double tau) {
  static const auto by_tau = [] {
    std::vector<std::pair<double, std::map<std::string, double>>> t;
    for (const auto& s : paper::learning_speed) {
      if (t.empty() || t.back().first != s.tau) t.push_back({s.tau, {}});
      t.back().second[s.sub_environment] = s.e2;
    }
    return t;
  }();
  static const std::map<std::string, double> none;
  for (const auto& [t, e2] : by_tau)
    if (std::abs(tau - t) < 1e-9) return e2;
  return none;
}

}  // namespace mosaic
