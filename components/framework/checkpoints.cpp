#include "framework/checkpoints.hpp"

#include "framework/lockstep.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

namespace mosaic {
namespace fs = std::filesystem;

std::string component_checkpoint_path(const std::string& dir, const std::string& component, ResumeCut cut) {
  return dir + "/" + component + "_seed" + std::to_string(cut.seed) + "_block" + std::to_string(cut.block) + ".ckpt";
}

std::string component_journal_path(const std::string& dir, const std::string& component, ResumeCut cut) {
  if (!cut.valid()) return dir + "/" + component + "_start.journal";
  return dir + "/" + component + "_seed" + std::to_string(cut.seed) + "_block" + std::to_string(cut.block) + ".journal";
}

namespace {
/// The cuts of `component`'s files "<component>_seed<s>_block<b><suffix>" in dir, in run order.
std::vector<ResumeCut> cuts_of_files(const std::string& dir, const std::string& component, const std::string& suffix) {
  std::set<std::pair<int, int>> found;
  std::error_code ec;
  const std::string prefix = component + "_seed";
  const std::string pattern = "%d_block%d%" + std::to_string(suffix.size() + 1) + "s";
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    if (f.rfind(prefix, 0) != 0 || f.size() < suffix.size() || f.compare(f.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    int s = -1, b = -1;
    char tail[16] = {};
    // "<seed>_block<block><suffix>", nothing else (another component's name may extend this one's).
    if (std::sscanf(f.c_str() + prefix.size(), pattern.c_str(), &s, &b, tail) == 3 && std::string(tail) == suffix && s >= 0 &&
        b >= 1 && f == component + "_seed" + std::to_string(s) + "_block" + std::to_string(b) + suffix)
      found.insert({s, b});
  }
  std::vector<ResumeCut> out;
  for (const auto& [s, b] : found) out.push_back({s, b});
  return out;
}
}  // namespace

std::vector<ResumeCut> component_cuts(const std::string& dir, const std::string& component) {
  return cuts_of_files(dir, component, ".ckpt");
}

std::vector<ResumeCut> component_journal_cuts(const std::string& dir, const std::string& component) {
  std::vector<ResumeCut> out;
  std::error_code ec;
  if (fs::exists(component_journal_path(dir, component, {}), ec)) out.push_back({});
  for (const ResumeCut& c : cuts_of_files(dir, component, ".journal")) out.push_back(c);
  return out;
}

ResumeCut consistent_cut(const std::string& dir, const std::vector<std::string>& components) {
  if (components.empty()) return {};
  std::set<std::pair<int, int>> common;
  bool first = true;
  for (const auto& c : components) {
    std::set<std::pair<int, int>> mine;
    for (const auto& cut : component_cuts(dir, c)) mine.insert({cut.seed, cut.block});
    if (first) {
      common = std::move(mine);
      first = false;
    } else {
      std::set<std::pair<int, int>> both;
      for (const auto& x : common)
        if (mine.count(x)) both.insert(x);
      common = std::move(both);
    }
  }
  if (common.empty()) return {};
  return {common.rbegin()->first, common.rbegin()->second};
}

std::vector<ResumeCut> resume_cuts(const std::string& dir, const std::vector<std::string>& components, int pipelines) {
  std::vector<ResumeCut> cuts;
  for (int j = 0; j < pipelines; ++j) {
    std::vector<std::string> names;
    for (const auto& n : components) {
      const std::string replica = n + "_p" + std::to_string(j);
      names.push_back(pipelines > 1 && !component_cuts(dir, replica).empty() ? replica : n);
    }
    cuts.push_back(consistent_cut(dir, names));
  }
  return cuts;
}

int pipeline_of_seed(int first_seed, int seeds, int pipelines, int seed) {
  int j = 0;
  while (j + 1 < pipelines && seed >= pipeline_seeds(first_seed, seeds, j + 1, pipelines).first) ++j;
  return j;
}

std::string format_cuts(const std::vector<ResumeCut>& cuts) {
  std::string s;
  for (size_t i = 0; i < cuts.size(); ++i)
    s += (i ? ";" : "") + std::to_string(cuts[i].seed) + ":" + std::to_string(cuts[i].block);
  return s;
}

std::vector<ResumeCut> parse_cuts(const std::string& text) {
  std::vector<ResumeCut> out;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t end = std::min(text.find(';', pos), text.size());
    const std::string part = text.substr(pos, end - pos);
    ResumeCut c;
    char extra = 0;
    if (std::sscanf(part.c_str(), "%d:%d%c", &c.seed, &c.block, &extra) != 2 || c.block < 0)
      throw std::runtime_error("resume_cuts: expected seed:block;..., got '" + text + "'");
    if (c.seed < 0) c = {};
    out.push_back(c);
    pos = end + 1;
  }
  return out;
}

ComponentCheckpoints::ComponentCheckpoints(const std::string& component, const std::string& task, const RunParameters& run)
    : dir_(run.checkpoint_dir), component_(component), task_(task), every_(run.checkpoint_every), pipeline_(run.pipeline),
      rejoin_(run.rejoin), journal_(run.journal) {
  if (!run.resume_cuts.empty()) cuts_ = parse_cuts(run.resume_cuts);
  if (dir_.empty()) return;
  char tau_hex[64];
  std::snprintf(tau_hex, sizeof tau_hex, "%a", run.tau);
  key_ = checkpoint_key({task, file_bytes(run.config), run.algorithm, tau_hex, run.quick ? "quick" : "full",
                         std::to_string(run.seeds), std::to_string(run.first_seed), std::to_string(run.pipelines)});
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw CheckpointError(dir_ + ": cannot make the checkpoint folder: " + ec.message());
}

ResumeCut ComponentCheckpoints::resume_cut() const {
  if (cuts_.empty()) return {};
  if (pipeline_ < 0) throw std::logic_error("an aggregating component reads resume_cuts()");
  if (static_cast<size_t>(pipeline_) >= cuts_.size())
    throw std::runtime_error("resume_cuts has " + std::to_string(cuts_.size()) + " cuts, pipeline " + std::to_string(pipeline_) + " needs one");
  return cuts_[static_cast<size_t>(pipeline_)];
}

void ComponentCheckpoints::write(Checkpoint c, ResumeCut cut, std::function<void()> before) const {
  c.header = {task_, key_, component_, cut.seed, cut.block};
  CheckpointWriter::instance().post([dir = dir_, component = component_, lane_of = lane_of_, c = std::move(c), cut,
                                     before = std::move(before)] {
    if (before) before();
    write_checkpoint(component_checkpoint_path(dir, component, cut), c);
    const auto lane = [&lane_of](int seed) { return lane_of ? lane_of(seed) : 0; };
    const std::vector<ResumeCut> mine = component_cuts(dir, component);  // in run order
    int newer = 0;
    ResumeCut oldest_kept = cut;
    for (auto it = mine.rbegin(); it != mine.rend(); ++it) {
      if (lane(it->seed) != lane(cut.seed)) continue;
      if (++newer <= kKeep) {
        oldest_kept = *it;
        continue;
      }
      std::error_code ec;
      fs::remove(component_checkpoint_path(dir, component, *it), ec);
    }
    // A rejoin replays from the latest checkpoint on (journal.hpp): the
    // segments before the oldest one kept, and the start's, are not needed.
    for (const ResumeCut& j : component_journal_cuts(dir, component)) {
      if (j.valid() && (lane(j.seed) != lane(cut.seed) || !mosaic::before(j, oldest_kept))) continue;
      std::error_code ec;
      fs::remove(component_journal_path(dir, component, j), ec);
    }
  });
}

Checkpoint ComponentCheckpoints::read(ResumeCut cut) const {
  return read_checkpoint(component_checkpoint_path(dir_, component_, cut), {task_, key_, component_, cut.seed, 0});
}

std::optional<Checkpoint> ComponentCheckpoints::read_latest(const std::string& log) const {
  std::optional<Checkpoint> latest;
  for (const ResumeCut& cut : cuts_) {
    if (!cut.valid()) continue;
    Checkpoint c = read(cut);
    if (!latest || c.integer(log + "_bytes") > latest->integer(log + "_bytes")) latest = std::move(c);
  }
  return latest;
}

void ComponentCheckpoints::clear() const { drop_after({}); }  // every cut comes after the run's start

void ComponentCheckpoints::drop_after(ResumeCut cut) const {
  if (dir_.empty()) return;
  for (const auto& c : component_cuts(dir_, component_))
    if (before(cut, c)) {
      std::error_code ec;
      fs::remove(component_checkpoint_path(dir_, component_, c), ec);
    }
  for (const auto& c : component_journal_cuts(dir_, component_))
    if (!c.valid() || before(cut, c)) {
      std::error_code ec;
      fs::remove(component_journal_path(dir_, component_, c), ec);
    }
}

ResumeCut ComponentCheckpoints::latest_cut() const {
  const std::vector<ResumeCut> mine = component_cuts(dir_, component_);
  return mine.empty() ? ResumeCut{} : mine.back();
}

}  // namespace mosaic
