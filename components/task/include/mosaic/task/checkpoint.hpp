// Checkpoints: the learned state of one part of a run (a library runner's
// seed, or one component of a component run) at a block boundary, so that a
// run killed at any point continues from its last completed block and gives
// the same bytes as a run that was never stopped.
//
// Format "mosaic-checkpoint 1", one record per line; every number is written
// in hexadecimal floating point (printf %a), so a file round-trips bit for bit
// (the style of modules_file.hpp):
//   mosaic-checkpoint 1
//   task pendulum
//   key 9f3c...                      content key of the run's configuration
//   part agent                       who wrote it ("seed" for a library runner, else the component's name)
//   seed 3
//   block 12                         blocks of this seed completed
//   integer next_step 480012         name, value
//   rng plant 1234 5678 ...          name, std::mt19937_64 state (operator<<)
//   matrix rl.0 225 1 0x1.9p-1 ...   name, rows, cols, values (column-major), every one finite
//   end 17                           how many records came before
// Writing is atomic: a temporary file in the same folder, fsync of the file,
// rename, fsync of the folder. Reading parses and checks the whole file
// (version, task, key, part, seed, every size bounded before anything is
// allocated, every number parses and is finite) before it returns: a file
// that does not fit is one CheckpointError naming the file, the line and the
// problem, and the caller gets nothing from it.
//
// Rows a run has produced so far (trial records) do not go into every
// checkpoint (that would cost O(blocks^2)): they are appended to a log beside
// it (AppendLog), and each checkpoint records the log's length and FNV-1a hash
// at its cut, so a resume reads exactly that prefix and checks it.
#pragma once

#include <Eigen/Dense>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "mosaic/core/arbiter.hpp"
#include "mosaic/core/control_step.hpp"
#include "mosaic/core/local_model_bank.hpp"
#include "mosaic/core/value_modules.hpp"

namespace mosaic {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct CheckpointHeader {
  std::string task;
  std::string key;   // checkpoint_key(...)
  std::string part;  // "seed" (library runner) or the component's name
  int seed = 0;
  int block = 0;     // blocks of `seed` completed
};

/// One checkpoint's contents: named integers, random-number states and
/// matrices. Names are single words (no white space).
class Checkpoint {
 public:
  CheckpointHeader header;
  /// The file it was read from ("" when made in memory), for error messages.
  std::string source;

  void put_integer(const std::string& name, long long v);
  void put_rng(const std::string& name, const std::mt19937_64& rng);
  void put_matrix(const std::string& name, const Eigen::MatrixXd& M);

  bool has(const std::string& name) const;
  /// Each throws CheckpointError naming the source and the record when it is missing.
  long long integer(const std::string& name) const;
  std::mt19937_64 rng(const std::string& name) const;
  const Eigen::MatrixXd& matrix(const std::string& name) const;
  /// matrix(name), checked to be rows x cols.
  const Eigen::MatrixXd& matrix(const std::string& name, Eigen::Index rows, Eigen::Index cols) const;

  /// Throws CheckpointError "<source>: <what>".
  [[noreturn]] void fail(const std::string& what) const;

  const std::map<std::string, long long>& integers() const { return integers_; }
  const std::map<std::string, std::string>& rngs() const { return rngs_; }
  const std::map<std::string, Eigen::MatrixXd>& matrices() const { return matrices_; }

 private:
  friend Checkpoint read_checkpoint(const std::string&, const CheckpointHeader&);
  std::map<std::string, long long> integers_;
  std::map<std::string, std::string> rngs_;  // operator<< text
  std::map<std::string, Eigen::MatrixXd> matrices_;
};

/// The 64-bit FNV-1a key, in hex, of a run's configuration: the task and
/// every field that changes the numbers (the experiment file's bytes, the
/// algorithm, tau, the schedule in use, ...), in order.
std::string checkpoint_key(const std::vector<std::string>& fields);
/// The bytes of `path` (for checkpoint_key); "" for an empty path (built-in
/// values). Throws CheckpointError naming the file if it cannot be read.
std::string file_bytes(const std::string& path);

/// Writes `text` to `path` atomically: a temporary file in the same folder,
/// fsync, rename, fsync of the folder. Throws CheckpointError naming the file.
void write_file_atomically(const std::string& path, const std::string& text);

void write_checkpoint(const std::string& path, const Checkpoint& c);
/// Reads and checks the whole file; `expected` gives the task, key, part and
/// seed the file must have (its block is the file's own). Throws CheckpointError.
Checkpoint read_checkpoint(const std::string& path, const CheckpointHeader& expected);

/// The process's one background writer of checkpoints: jobs run one at a
/// time in the order they were posted, off the caller's thread, so the fsyncs
/// of a checkpoint (about 9 ms on this project's disk) do not stall a
/// lock-step run or a seed's loop. A job that throws is reported on stderr
/// in one line ("checkpoint: ..."); the run goes on and a resume uses an
/// earlier checkpoint. Jobs still queued at exit are finished first; a job
/// lost to SIGKILL leaves no file (each file is written atomically).
class CheckpointWriter {
 public:
  static CheckpointWriter& instance();
  /// Queues `job`; when kMaxQueued jobs wait already (a disk slower than the
  /// run), waits for room, so memory stays bounded and the run slows to the disk.
  void post(std::function<void()> job);
  static constexpr size_t kMaxQueued = 64;
  /// Waits until every job posted so far has run.
  void drain();
  ~CheckpointWriter();

 private:
  CheckpointWriter() = default;
  void run();
  std::mutex mutex_;
  std::condition_variable wake_, idle_, room_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false, busy_ = false;
  std::thread thread_;
};

/// An append-only text log with a running FNV-1a hash of its bytes.
class AppendLog {
 public:
  AppendLog() = default;
  AppendLog(const AppendLog&) = delete;
  AppendLog& operator=(const AppendLog&) = delete;
  ~AppendLog();
  /// Starts `path` afresh (keep_bytes 0) or keeps exactly its first
  /// keep_bytes bytes, which must hash to keep_hash (a checkpoint's cut);
  /// anything after them (written after that checkpoint) is cut off.
  void open(const std::string& path, std::uint64_t keep_bytes = 0, std::uint64_t keep_hash = kEmptyHash);
  bool is_open() const { return fd_ >= 0; }
  /// Writes `text` at the end (no fsync).
  void append(const std::string& text);
  /// fsyncs what was appended: before the checkpoint that records bytes() and hash() is written.
  void sync();
  /// A duplicate of the log's descriptor, for a CheckpointWriter job that
  /// fsyncs it (fsync_and_close) before writing the checkpoint.
  int dup_fd() const;
  static void fsync_and_close(int fd, const std::string& path);
  /// Each (descriptor, path) of `fds`, every one closed whatever fails; throws the first failure.
  static void fsync_and_close(const std::vector<std::pair<int, std::string>>& fds);
  std::uint64_t bytes() const { return bytes_; }
  std::uint64_t hash() const { return hash_; }
  const std::string& path() const { return path_; }

  static constexpr std::uint64_t kEmptyHash = 1469598103934665603ull;
  /// h extended by `text` (FNV-1a 64; the input journal's record hash too).
  static std::uint64_t extend(std::uint64_t h, std::string_view text);

 private:
  int fd_ = -1;
  std::string path_;
  std::uint64_t bytes_ = 0, hash_ = kEmptyHash;
};

/// A log's cut in a checkpoint: its length and hash as "<name>_bytes" and "<name>_hash".
void put_log_cut(Checkpoint& c, const std::string& name, const AppendLog& log);
/// The rows of the log at `path` that checkpoint `c` counts under `name`
/// (put_log_cut), each `width` values, checked (throws CheckpointError naming the file).
std::vector<std::vector<double>> logged_rows(const Checkpoint& c, const std::string& name, const std::string& path, size_t width);
/// Opens `log` at `path` cut to what `c` counts under `name`, to append after it.
void reopen_log(AppendLog& log, const Checkpoint& c, const std::string& name, const std::string& path);
/// A rejoin's log (restart: rejoin, framework/journal.hpp): every whole row
/// at `path` (a last row cut short by a kill is cut off the file), each
/// `width` values; when `c` is given, the log must begin with the rows it
/// counts under `name`. `log` is then opened after the rows. No file and no
/// `c`: no rows. Throws CheckpointError naming the file.
std::vector<std::vector<double>> rejoin_log(AppendLog& log, const Checkpoint* c, const std::string& name, const std::string& path,
                                            size_t width);

/// The whole file at `path`, `what` it is for messages ("a checkpoint"): a
/// folder, a file that cannot be read or one over 1 GiB is a CheckpointError
/// naming it, checked before anything is read.
std::string read_whole_file(const std::string& path, const char* what);

/// The first `bytes` bytes of the log at `path`, checked against `hash`
/// (throws CheckpointError naming the file when it is shorter or differs).
std::string read_log_prefix(const std::string& path, std::uint64_t bytes, std::uint64_t hash);
/// One line per row of hexadecimal floats, `width` values each.
std::string format_row(const std::vector<double>& row);
/// Parses rows written by format_row; every value finite. Throws CheckpointError "<path>:<line>: ...".
std::vector<std::vector<double>> parse_rows(const std::string& text, const std::string& path, size_t width);

/// The learned parts of the core's banks under a name prefix (e.g. "reward").
/// put_* copies the learned model in; restore_* checks every shape on a copy
/// first and changes the target only when all of it fits (else CheckpointError).
void put_bank(Checkpoint& c, const std::string& prefix, const LocalModelBank& bank);
void restore_bank(const Checkpoint& c, const std::string& prefix, LocalModelBank& bank);
void put_value_modules(Checkpoint& c, const std::string& prefix, const ValueModules& rl);
void restore_value_modules(const Checkpoint& c, const std::string& prefix, ValueModules& rl);
void put_model(Checkpoint& c, const std::string& prefix, const std::vector<Eigen::MatrixXd>& W);
std::vector<Eigen::MatrixXd> get_model(const Checkpoint& c, const std::string& prefix);
void put_arbiter(Checkpoint& c, const std::string& prefix, const Arbiter& a);
void restore_arbiter(const Checkpoint& c, const std::string& prefix, Arbiter& a);
/// Value modules derived, not learned (LqrValueModules: fixed during control,
/// a function of the pretrained reward and forward modules): nothing to
/// restore, so put_value_modules records their FNV-1a fingerprint (every
/// module's P, p, v, B and tau, bit for bit) as "<prefix>.derived", and
/// restore_value_modules refuses a checkpoint whose fingerprint is not the
/// target's (modules derived from other banks, or by another build).
std::uint64_t derived_modules_fingerprint(const LqrModuleBank& bank);
/// The whole MOSAIC-MR learner (its reward and forward banks, value modules
/// and arbiter) under `prefix`; restore_learner changes nothing unless every part fits.
void put_learner(Checkpoint& c, const std::string& prefix, const MosaicMrLearner& learner);
void restore_learner(const Checkpoint& c, const std::string& prefix, MosaicMrLearner& learner);

/// How a library runner checkpoints its seeds: every `every` blocks (and
/// after a seed's last) it writes <dir>/seed_<n>.ckpt, beside the seed's row
/// logs <dir>/seed_<n>.<log> (trial records, ...); with `resume` a seed
/// whose checkpoint exists continues from it (a finished seed is restored
/// whole, nothing re-run).
struct SeedCheckpointing {
  std::string dir;
  std::string key;
  int every = 0;  // blocks; 0: no checkpoints
  bool resume = false;
};
/// A run that failed (not one that was killed) leaves nothing, not even its
/// checkpoints: it would fail again where it failed. A resume's checkpoints
/// are the user's and stay. Waits for the CheckpointWriter first.
void discard_failed_run(const SeedCheckpointing& how);
/// Resuming: reads and checks every checkpoint of seeds [first_seed,
/// first_seed + seeds) that exists, before any seed runs, so that a resume
/// with other options (another key) stops before it writes anything: a seed
/// without a checkpoint would otherwise start afresh under the other options
/// and leave its checkpoints beside the run's. Throws CheckpointError naming the file.
void check_seed_checkpoints(const SeedCheckpointing& how, const std::string& task, int first_seed, int seeds);
std::string seed_checkpoint_path(const std::string& dir, int seed);
std::string seed_log_path(const std::string& dir, int seed, const std::string& log);
inline std::string seed_trials_path(const std::string& dir, int seed) { return seed_log_path(dir, seed, "trials"); }

/// One seed's checkpoints in a library runner (`how` may be null: none):
/// resumed() reads the seed's last checkpoint, whole and checked, before
/// anything is used; rows() gives a log's rows it counts, checked, and
/// continue_logs() reopens the logs after them once everything is checked; append() adds rows; write() posts the checkpoint after a
/// block to the process's CheckpointWriter, which fsyncs the logs first and
/// records their cuts (put_log_cut) in it.
class SeedCheckpoint {
 public:
  SeedCheckpoint(const SeedCheckpointing* how, const std::string& task, int seed, std::vector<std::string> logs);
  /// Resuming, and the seed has a checkpoint: it (its block at most `blocks`).
  std::optional<Checkpoint> resumed(int blocks) const;
  /// The rows of log `i` that `c` counts, `width` values each.
  std::vector<std::vector<double>> rows(const Checkpoint& c, size_t i, size_t width) const;
  /// The seed goes on after resumed checkpoint `c`: every log cut to what it counts, to append.
  void continue_logs(const Checkpoint& c);
  /// A seed that starts afresh: its logs, empty (when checkpoints are written).
  void start();
  /// Whether a checkpoint is due after block `block` (`last`: the seed's last block).
  bool due(int block, bool last) const { return how_ && how_->every > 0 && (last || block % how_->every == 0); }
  void append(size_t i, const std::vector<double>& row) { logs_[i].append(format_row(row)); }
  void write(Checkpoint c, int block);
  const CheckpointHeader& expected() const { return expected_; }

 private:
  const SeedCheckpointing* how_;
  CheckpointHeader expected_;
  std::vector<std::string> names_;
  std::vector<AppendLog> logs_;
};

}  // namespace mosaic
