#include "framework/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace mosaic {
namespace {

uint64_t fnv1a(std::string_view bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

constexpr size_t kRecordHead = sizeof(uint32_t) + sizeof(uint64_t);

/// Writes all of `bytes` to fd (a short write is continued; EINTR retried).
std::string write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return std::strerror(errno);
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return "";
}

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
  const uint64_t h = fnv1a(std::string_view(pending_).substr(head + kRecordHead));
  std::memcpy(pending_.data() + head, &n, sizeof n);
  std::memcpy(pending_.data() + head + sizeof n, &h, sizeof h);
}

void InputJournal::commit() {
  if (pending_.empty()) return;
  if (fd_ < 0) throw std::logic_error("InputJournal::commit before begin");
  if (const std::string why = write_all(fd_, pending_); !why.empty()) throw CheckpointError(path_ + ": cannot write the journal: " + why);
  pending_.clear();
}

void InputJournal::begin(ResumeCut cut) {
  if (!on_ || replaying_) return;
  if (fd_ >= 0) commit();  // what was used before the cut belongs to the segment before it
  close();
  path_ = component_journal_path(dir_, component_, cut);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw CheckpointError(path_ + ": cannot make the journal: " + std::strerror(errno));
  if (const std::string why = write_all(fd_, header()); !why.empty()) throw CheckpointError(path_ + ": cannot write the journal: " + why);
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
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    if (!in) throw CheckpointError(path + ": cannot read the journal");
    const std::string bytes = ss.str();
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
      if (!whole || fnv1a(body) != h) {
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
