// Input journals: what lets one learner process be restarted in place while
// the rest of the run waits (`restart: rejoin` in a launch file; issue 14,
// item 3), and still give the bytes of an uninterrupted run.
//
// A learner's state after step k is a function of its checkpoint at the last
// cut and of the inputs it used since, in the order it used them (the
// lock-step makes every step's computation depend on that step's messages
// only). So a learner that journals (checkpoints.hpp and this) writes, next
// to each checkpoint, a segment with every input it uses after that cut:
// <dir>/<component>_seed<s>_block<b>.journal (<component>_start.journal
// before the first cut). A restarted learner loads its own latest checkpoint,
// replays the segments from that cut on through its own subscription
// callbacks with its publishers muted (Replayable::set_muted: the last
// message of each is kept, not sent), and so is where it was when it died:
// in the state of a live learner that lost the messages then in flight. The
// lock-step's stall recovery (lockstep.hpp Replayable, StepDeadline) brings
// those again: the plant, which has held its State meanwhile (simulated time
// stands still), publishes it again, every learner answers with its last
// messages, and the rejoined one goes on.
//
// Write-ahead: inputs are held in memory as they are used and written with
// one write() before the learner publishes anything computed from them
// (commit()). A process killed after that loses none of them (the kernel
// keeps what write() took); what it used after its last commit fed no output,
// so its peers still wait for that output and send those inputs again. A
// record cut short by the kill is the last of its segment and is dropped.
// A machine that loses power loses the page cache too: then the whole run
// restarts from its last common checkpoint (restart: on-failure).
//
// Records: u32 body length, u64 FNV-1a of the body, body = u8 topic tag (in
// the order topic() registered them) + the message's fields in IDL order
// (encode_message). A segment starts with the line
// "mosaic-journal 1 <component> <checkpoint key>\n": a journal of another
// component or another run's options is refused, naming the file.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "framework/checkpoints.hpp"
#include "framework/lockstep.hpp"

namespace mosaic {

/// The largest journal record accepted (a message of the run is far smaller).
inline constexpr uint32_t kMaxJournalRecord = 1u << 20;

namespace journal_detail {
template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};
inline void put_count(std::string& out, size_t n) {
  const uint32_t c = static_cast<uint32_t>(n);
  out.append(reinterpret_cast<const char*>(&c), sizeof c);
}
/// Reads a u32 count of entries of at least `entry` bytes each; false when more than what is left could hold.
inline bool get_count(std::string_view& in, size_t entry, size_t& n) {
  uint32_t c;
  if (in.size() < sizeof c) return false;
  std::memcpy(&c, in.data(), sizeof c);
  in.remove_prefix(sizeof c);
  n = c;
  return n <= in.size() / entry;
}
template <class T>
void put_value(std::string& out, const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    out.push_back(v ? 1 : 0);
  } else if constexpr (std::is_arithmetic_v<T>) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    put_count(out, v.size());
    out.append(v);
  } else {
    static_assert(is_vector<T>::value, "a message field is a number, a string or a sequence");
    put_count(out, v.size());
    for (const auto& e : v) put_value(out, e);
  }
}
template <class T>
bool get_value(std::string_view& in, T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    if (in.empty()) return false;
    const unsigned char b = static_cast<unsigned char>(in.front());
    in.remove_prefix(1);
    v = b == 1;
    return b <= 1;
  } else if constexpr (std::is_arithmetic_v<T>) {
    if (in.size() < sizeof v) return false;
    std::memcpy(&v, in.data(), sizeof v);
    in.remove_prefix(sizeof v);
    return true;
  } else if constexpr (std::is_same_v<T, std::string>) {
    size_t n;
    if (!get_count(in, 1, n)) return false;
    v.assign(in.data(), n);
    in.remove_prefix(n);
    return true;
  } else {
    size_t n;
    using E = typename T::value_type;
    if (!get_count(in, std::is_arithmetic_v<E> ? sizeof(E) : sizeof(uint32_t), n)) return false;
    v.resize(n);
    for (auto& e : v)
      if (!get_value(in, e)) return false;
    return true;
  }
}
}  // namespace journal_detail

/// Appends m's fields in IDL order (for_each_field): numbers as their bytes,
/// strings and sequences as a u32 count and then the entries.
template <class M>
void encode_message(const M& m, std::string& out) {
  for_each_field(m, [&out](const char*, const auto& v) { journal_detail::put_value(out, v); });
}
/// Reads exactly one M from `bytes`: false when they are short, a count is
/// beyond what is left, a boolean is neither 0 nor 1, or bytes are left over.
/// No count can make it allocate more than `bytes` holds.
template <class M>
bool decode_message(std::string_view bytes, M& m) {
  bool ok = true;
  for_each_field(m, [&](const char*, auto& v) { ok = ok && journal_detail::get_value(bytes, v); });
  return ok && bytes.empty();
}

/// One learner's journal (see above). Off unless open()ed with on.
class InputJournal {
 public:
  using Owner = std::shared_ptr<const void>;
  InputJournal() = default;
  InputJournal(const InputJournal&) = delete;
  InputJournal& operator=(const InputJournal&) = delete;
  ~InputJournal();

  /// `on`: this process journals (its launch-file group has restart: rejoin
  /// and the run a checkpoint folder); the files go beside ckpt's.
  void open(const ComponentCheckpoints& ckpt, bool on);
  bool on() const { return on_; }
  bool replaying() const { return replaying_; }

  /// Registers a topic whose messages the component uses: replay() gives
  /// each of its records, decoded into a new M, to `take` (the subscription's
  /// own callback). Returns the tag for used().
  template <class M>
  int topic(std::function<void(const M&, const Owner&)> take) {
    takers_.push_back([take = std::move(take)](std::string_view bytes) {
      auto m = std::make_shared<M>();
      if (!decode_message(bytes, *m)) return false;
      take(*m, m);
      return true;
    });
    return static_cast<int>(takers_.size()) - 1;
  }
  /// Message m of topic `tag` has been used (call in the order of use).
  /// Inline, the test only: most runs journal nothing, and the encoding
  /// (record) stays out of the control step's code (README "Speed and memory").
  template <class M>
  void used(int tag, const M& m) {
    if (on_ && !replaying_) [[unlikely]]
      record(tag, m);
  }
  /// Writes what used() gathered since the last commit (one write()); call
  /// before publishing anything computed from it. Throws naming the file.
  void commit();
  /// A checkpoint of `cut` has just been filled (invalid: the run starts
  /// afresh): later inputs go to that cut's segment, made anew.
  void begin(ResumeCut cut);
  /// A rejoin: gives every record of the segments from `from` on (invalid:
  /// from the run's start), in order, to the registered takers, then goes on
  /// journaling at the end of the last one. A record cut short at the end of
  /// the last segment is removed; anything else that does not read is a
  /// CheckpointError naming the file. Returns the records replayed.
  long long replay(ResumeCut from);

 private:
  /// used()'s record: the tag and m's encoding, sealed into pending_.
  template <class M>
  [[gnu::noinline, gnu::cold]] void record(int tag, const M& m) {
    const size_t head = pending_.size();
    pending_.append(sizeof(uint32_t) + sizeof(uint64_t), '\0');
    pending_.push_back(static_cast<char>(tag));
    encode_message(m, pending_);
    seal(head);
  }
  void seal(size_t head);
  void close();
  std::string header() const;
  bool on_ = false, replaying_ = false;
  std::string dir_, component_, key_, path_;
  int fd_ = -1;
  std::string pending_;
  std::vector<std::function<bool(std::string_view)>> takers_;
};

/// "<component>: rejoins the run from ... and N journaled inputs" on stderr.
void log_rejoin(const std::string& component, ResumeCut cut, long long records);

/// What a learner does with each State it takes, before its step: tells
/// `blocks` the State's (seed, block); when that ends a block at a cut
/// (ComponentCheckpoints::due), `fill` puts the component's learned state
/// into a checkpoint, written with next_step = `step` (the State a resume
/// starts from: the learned state is the one after the ended block), and the
/// journal goes on in the cut's segment (made before the checkpoint can be on
/// disk, so a checkpoint never lacks its segment).
template <class Fill>
[[gnu::noinline]] void checkpoint_at_new_block(BlockTracker& blocks, const ComponentCheckpoints& ckpt, InputJournal& journal,
                                               int seed, int block, uint64_t step, Fill&& fill);
template <class Fill>
inline void checkpoint_at_block_end(BlockTracker& blocks, const ComponentCheckpoints& ckpt, InputJournal& journal, int seed,
                                    int block, uint64_t step, Fill&& fill) {
  // Inline, every step but a block's first: one comparison, no call.
  if (blocks.same_block(seed, block)) [[likely]] return;
  checkpoint_at_new_block(blocks, ckpt, journal, seed, block, step, std::forward<Fill>(fill));
}
/// checkpoint_at_block_end at the first State of a block.
template <class Fill>
void checkpoint_at_new_block(BlockTracker& blocks, const ComponentCheckpoints& ckpt, InputJournal& journal, int seed, int block,
                             uint64_t step, Fill&& fill) {
  const auto [ended, seed_ends] = blocks.next(seed, block);
  if (!ended.valid() || !ckpt.due(ended.block, seed_ends)) return;
  Checkpoint c;
  fill(c);
  c.put_integer("next_step", static_cast<long long>(step));
  journal.begin(ended);
  ckpt.write(std::move(c), ended);
}

/// A learner's start, the other end of checkpoint_at_block_end, called at the
/// end of its configure (its subscriptions registered with `journal`):
/// - rejoining (restart: rejoin; ComponentCheckpoints::rejoining), `restore`
///   puts its own latest checkpoint back (none: it starts as at the run's
///   start) and the journal from that cut on is replayed through its
///   callbacks with `publishers` muted; it is then where it was when its
///   process died, and waits for the step its peers are at;
/// - resuming (--resume), `restore(c, cut)` puts the cut's checkpoint (this
///   component's file of it, read and checked) back; files of later cuts go;
/// - starting afresh, this component's files of an earlier run in the folder go.
/// `blocks` goes on from the cut restored.
template <class Restore>
void resume_at_cut(BlockTracker& blocks, const ComponentCheckpoints& ckpt, InputJournal& journal,
                   std::initializer_list<Mutable*> publishers, Restore&& restore) {
  journal.open(ckpt, ckpt.journaling());
  if (ckpt.rejoining()) {
    const ResumeCut cut = ckpt.latest_cut();
    if (cut.valid()) {
      restore(ckpt.read(cut), cut);
      blocks.resume(cut);
    }
    for (Mutable* p : publishers) p->set_muted(true);
    const long long records = journal.replay(cut);
    for (Mutable* p : publishers) p->set_muted(false);
    log_rejoin(ckpt.component(), cut, records);
    return;
  }
  const ResumeCut cut = ckpt.resume_cut();
  if (!cut.valid()) {
    ckpt.clear();
    journal.begin({});
    return;
  }
  ckpt.drop_after(cut);
  restore(ckpt.read(cut), cut);
  blocks.resume(cut);
  journal.begin(cut);
}

}  // namespace mosaic
