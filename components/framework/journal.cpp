#include "framework/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

#include "mosaic/task/durable_file.hpp"

namespace mosaic {
namespace {

/// A record's hash: FNV-1a 64, as the append-only logs use.
uint64_t record_hash(std::string_view body) { return AppendLog::extend(AppendLog::kEmptyHash, body); }

constexpr size_t kRecordHead = sizeof(uint32_t) + sizeof(uint64_t);

}  // namespace

InputJournal::~InputJournal() { close(); }

void InputJournal::open(const ComponentCheckpoints& ckpt, bool on) {
  close();
  on_ = on && ckpt.enabled();
  dir_ = ckpt.dir();
  component_ = ckpt.component();
  key_ = ckpt.key();
}

std::string InputJournal::header() const { return "mosaic-journal 1 " + component_ + " " + key_ + "\n"; }

void InputJournal::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void InputJournal::seal(size_t head) {
  const size_t body = pending_.size() - head - kRecordHead;
  if (body > kMaxJournalRecord) throw CheckpointError(path_ + ": a journal record of " + std::to_string(body) + " bytes (at most " +
                                                      std::to_string(kMaxJournalRecord) + ")");
  const uint32_t n = static_cast<uint32_t>(body);
  const uint64_t h = record_hash(std::string_view(pending_).substr(head + kRecordHead));
  std::memcpy(pending_.data() + head, &n, sizeof n);
  std::memcpy(pending_.data() + head + sizeof n, &h, sizeof h);
}

void InputJournal::commit() {
  if (pending_.empty()) return;
  if (fd_ < 0) throw std::logic_error("InputJournal::commit before begin");
  if (const int err = write_all(fd_, pending_)) throw CheckpointError(path_ + ": cannot write the journal: " + std::strerror(err));
  pending_.clear();
}

void InputJournal::begin(ResumeCut cut) {
  if (!on_ || replaying_) return;
  if (fd_ >= 0) commit();  // what was used before the cut belongs to the segment before it
  close();
  path_ = component_journal_path(dir_, component_, cut);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw CheckpointError(path_ + ": cannot make the journal: " + std::strerror(errno));
  if (const int err = write_all(fd_, header())) throw CheckpointError(path_ + ": cannot write the journal: " + std::strerror(err));
}

long long InputJournal::replay(ResumeCut from) {
  if (!on_) throw CheckpointError(component_ + ": a rejoin needs the input journal (restart: rejoin and a checkpoint folder)");
  std::vector<ResumeCut> segments;
  for (const ResumeCut& c : component_journal_cuts(dir_, component_))
    if (!before(c, from)) segments.push_back(c);
  if (segments.empty() || !(segments.front() == from))
    throw CheckpointError(component_journal_path(dir_, component_, from) +
                          ": missing, so this component cannot rejoin from its checkpoint (was the run started with restart: rejoin?)");
  long long records = 0;
  replaying_ = true;
  for (size_t i = 0; i < segments.size(); ++i) {
    const std::string path = component_journal_path(dir_, component_, segments[i]);
    const std::string bytes = read_whole_file(path, "a journal segment");
    const std::string head = header();
    if (bytes.compare(0, head.size(), head) != 0)
      throw CheckpointError(path + ": not this component's journal of this run (its first line is not '" + head.substr(0, head.size() - 1) + "')");
    size_t pos = head.size();
    const bool last = i + 1 == segments.size();
    while (pos < bytes.size()) {
      uint32_t n = 0;
      uint64_t h = 0;
      const bool whole_head = bytes.size() - pos >= kRecordHead;
      if (whole_head) {
        std::memcpy(&n, bytes.data() + pos, sizeof n);
        std::memcpy(&h, bytes.data() + pos + sizeof n, sizeof h);
      }
      const bool whole = whole_head && n <= kMaxJournalRecord && n >= 1 && bytes.size() - pos - kRecordHead >= n;
      const std::string_view body = whole ? std::string_view(bytes).substr(pos + kRecordHead, n) : std::string_view();
      if (!whole || record_hash(body) != h) {
        // Cut short (or torn) by the kill: only the last record of the last segment can be.
        if (last && (!whole || pos + kRecordHead + n == bytes.size())) {
          if (::truncate(path.c_str(), static_cast<off_t>(pos)) != 0)
            throw CheckpointError(path + ": cannot cut off its torn last record: " + std::strerror(errno));
          break;
        }
        throw CheckpointError(path + ": record " + std::to_string(records + 1) + " at byte " + std::to_string(pos) + " is damaged");
      }
      const size_t tag = static_cast<unsigned char>(body.front());
      if (tag >= takers_.size() || !takers_[tag](body.substr(1)))
        throw CheckpointError(path + ": record " + std::to_string(records + 1) + " at byte " + std::to_string(pos) +
                              " is not a message this component takes");
      ++records;
      pos += kRecordHead + n;
    }
  }
  replaying_ = false;
  // Journaling goes on at the end of the last segment (a cut crossed in the
  // replay began no segment: its segment is one of those replayed).
  close();
  path_ = component_journal_path(dir_, component_, segments.back());
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw CheckpointError(path_ + ": cannot reopen the journal: " + std::strerror(errno));
  return records;
}

void log_rejoin(const std::string& component, ResumeCut cut, long long records) {
  if (cut.valid())
    std::fprintf(stderr, "%s: rejoins the run from its checkpoint after seed %d, block %d and %lld journaled inputs\n", component.c_str(),
                 cut.seed, cut.block, records);
  else
    std::fprintf(stderr, "%s: rejoins the run from its start and %lld journaled inputs\n", component.c_str(), records);
}

}  // namespace mosaic
