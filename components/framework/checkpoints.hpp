// Checkpoints of a component run (issue 14, item 4): every component writes
// its own part of the run's state at block boundaries into the run's
// checkpoint folder, as <component>_seed<s>_block<b>.ckpt (the format of
// mosaic/task/checkpoint.hpp). A resume takes, per pipeline, the consistent
// cut: the latest (seed, block) for which EVERY component of the launch file
// has its file; each component then loads its own file of that cut, the plant
// publishes the cut's next State, and the lock-step continues. The numbers
// are those of the uninterrupted run.
//
// Which blocks: a component writes after block b of seed s when b is a
// multiple of `every`, and always after a seed's last block (the learners see
// that as the seed changing), so every component writes the same cuts.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "framework/parameters.hpp"
#include "mosaic/task/checkpoint.hpp"

namespace mosaic {

/// A cut: blocks [1, block] of seed `seed` are done (seed < 0: none, start afresh).
struct ResumeCut {
  int seed = -1;
  int block = 0;
  bool valid() const { return seed >= 0; }
  bool operator==(const ResumeCut& o) const { return seed == o.seed && block == o.block; }
};
/// Run order of cuts (an invalid cut, the run's start, comes first).
inline bool before(ResumeCut a, ResumeCut b) {
  if (!a.valid() || !b.valid()) return !a.valid() && b.valid();
  return a.seed != b.seed ? a.seed < b.seed : a.block < b.block;
}

/// The checkpoint file of `component` for a cut.
std::string component_checkpoint_path(const std::string& dir, const std::string& component, ResumeCut cut);

/// The cuts present in `dir` for `component` (its files), in (seed, block) order.
std::vector<ResumeCut> component_cuts(const std::string& dir, const std::string& component);

/// The input-journal segment of `component` after `cut` (invalid cut: from
/// the run's start), beside its checkpoints (framework/journal.hpp).
std::string component_journal_path(const std::string& dir, const std::string& component, ResumeCut cut);
/// The segments present for `component`, in run order; the start segment, if there, first (as an invalid cut).
std::vector<ResumeCut> component_journal_cuts(const std::string& dir, const std::string& component);

/// The latest cut every one of `components` has a file for; invalid when one has none.
/// Seeds run in increasing order within a pipeline, so (seed, block) order is run order.
ResumeCut consistent_cut(const std::string& dir, const std::vector<std::string>& components);

/// Each pipeline's consistent cut over the run's component names (every
/// process's, from the launch file): a replicated component's files are
/// <name>_p<j>_..., an aggregating one's (or any, with one pipeline) <name>_....
std::vector<ResumeCut> resume_cuts(const std::string& dir, const std::vector<std::string>& components, int pipelines);

/// The pipeline whose seed share (lockstep.hpp pipeline_seeds) holds `seed`:
/// an aggregating component's lane of a seed (ComponentCheckpoints::set_lanes).
int pipeline_of_seed(int first_seed, int seeds, int pipelines, int seed);

/// "s:b" for each pipeline's cut, ";"-separated (the run parameter resume_cuts), and back.
std::string format_cuts(const std::vector<ResumeCut>& cuts);
std::vector<ResumeCut> parse_cuts(const std::string& text);

/// One component's checkpoints, from the run parameters (checkpoint_dir,
/// checkpoint_every, resume_cuts) and its instance name.
class ComponentCheckpoints {
 public:
  ComponentCheckpoints() = default;
  /// `task` and the run's options make the content key a resume must match.
  ComponentCheckpoints(const std::string& component, const std::string& task, const RunParameters& run);

  bool enabled() const { return !dir_.empty() && every_ > 0; }
  /// Whether block `block` of a seed ends at a cut (see above).
  bool due(int block, bool seed_ends) const { return enabled() && (seed_ends || block % every_ == 0); }
  /// Writes c (its header filled here) as this component's file of `cut`,
  /// then removes its files older than the last kKeep cuts of the cut's
  /// lane (the pipeline its seed runs in, lane_of; one lane by default): in
  /// lock-step no component is more than one block ahead of another, so the
  /// consistent cut is always among every component's last kKeep files.
  /// The file is written by the process's CheckpointWriter (in order, off the
  /// lock-step path); `before` (may be empty) runs there first (the recorder
  /// fsyncs its log).
  void write(Checkpoint c, ResumeCut cut, std::function<void()> before = {}) const;
  static constexpr int kKeep = 3;
  /// For a component that sees several pipelines (the recorder): the lane of a seed.
  void set_lanes(std::function<int(int seed)> lane_of) { lane_of_ = std::move(lane_of); }
  /// The cut to resume from for pipeline `pipeline` (for an aggregating
  /// component, pipeline -1: see resume_cuts()); invalid: start afresh.
  ResumeCut resume_cut() const;
  /// Every pipeline's cut (an aggregating component's view).
  const std::vector<ResumeCut>& resume_cuts() const { return cuts_; }
  /// Reads this component's file of `cut` (throws CheckpointError naming it).
  Checkpoint read(ResumeCut cut) const;
  /// An aggregating component's resume: its file, among every pipeline's
  /// cut, that counts the most rows of its log `log` (put_log_cut): the log
  /// is append-only, so that file's rows hold every other cut's too. None
  /// when no pipeline has a cut. Throws CheckpointError naming a bad file.
  std::optional<Checkpoint> read_latest(const std::string& log) const;
  /// This component's log `log` in the folder: <dir>/<component>.<log>.
  std::string log_path(const std::string& log) const { return dir_ + "/" + component_ + "." + log; }
  /// Starting afresh: removes this component's files (checkpoints and
  /// journal segments) of an earlier run in the folder.
  void clear() const;
  /// Resuming at `cut`: removes this component's files of later cuts (an
  /// earlier start of the run wrote them; a rejoin must not take them for this one's).
  void drop_after(ResumeCut cut) const;
  /// This component's own latest checkpoint in the folder (a rejoin's start; invalid: none).
  ResumeCut latest_cut() const;
  /// This process rejoins a running run (RunParameters::rejoin) / journals its inputs (RunParameters::journal).
  bool rejoining() const { return rejoin_; }
  bool journaling() const { return journal_ && enabled(); }
  const std::string& dir() const { return dir_; }
  const std::string& component() const { return component_; }
  const std::string& key() const { return key_; }

 private:
  std::string dir_, component_, task_, key_;
  int every_ = 0, pipeline_ = 0;
  bool rejoin_ = false, journal_ = false;
  std::vector<ResumeCut> cuts_;
  std::function<int(int)> lane_of_;
};

}  // namespace mosaic

namespace mosaic {

/// A learner's view of block boundaries in the State stream: next() is called
/// with each State's (seed, block) before the State is taken and returns the
/// block that has just ended (invalid when none) and whether its seed ended.
class BlockTracker {
 public:
  /// Resuming at `cut`: its blocks are done and its file is on disk already.
  void resume(ResumeCut cut) {
    seed_ = cut.seed;
    block_ = cut.block;
    written_ = cut;
  }
  /// Whether State(seed, block) is in the block seen last: then next()
  /// would end no block and change nothing (the per-step fast path).
  bool same_block(int seed, int block) const { return seed == seed_ && block == block_; }
  std::pair<ResumeCut, bool> next(int seed, int block) {
    ResumeCut ended;
    bool seed_ends = false;
    if (seed_ >= 0 && !same_block(seed, block)) {
      ended = {seed_, block_};
      seed_ends = seed != seed_;
    }
    seed_ = seed;
    block_ = block;
    if (ended == written_) ended = {};
    return {ended, seed_ends};
  }

 private:
  int seed_ = -1, block_ = 0;
  ResumeCut written_;
};

}  // namespace mosaic
