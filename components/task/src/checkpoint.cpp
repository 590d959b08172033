#include "mosaic/task/checkpoint.hpp"

#include "mosaic/task/durable_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace mosaic {
namespace fs = std::filesystem;

namespace {

constexpr const char* kMagic = "mosaic-checkpoint";
constexpr int kVersion = 1;
/// No checkpoint of this project comes near these (the largest matrix is an
/// arbiter's (reward x forward) x RL counts, 256^3 at the banks' stated
/// bounds): checked before anything is allocated, as is the line's length.
constexpr long long kMaxEntries = 1ll << 24;
constexpr long long kMaxRecords = 1ll << 20;
/// A file larger than this is refused before it is read.
constexpr std::uintmax_t kMaxFileBytes = 1ull << 30;

void check_name(const std::string& name) {
  if (name.empty() || name.find_first_of(" \t\r\n") != std::string::npos)
    throw CheckpointError("checkpoint record name '" + name + "' must be one word");
}

}  // namespace

std::string read_whole_file(const std::string& path, const char* what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw CheckpointError(path + ": is a folder, not " + what);
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw CheckpointError(path + ": cannot read " + what + ": " + ec.message());
  if (size > kMaxFileBytes) throw CheckpointError(path + ": " + std::to_string(size) + " bytes, more than any " + what);
  std::ifstream f(path, std::ios::binary);
  if (!f) throw CheckpointError(path + ": cannot read " + what + ": " + std::strerror(errno));
  std::ostringstream all;
  all << f.rdbuf();
  return all.str();
}

namespace {

struct Reader {
  std::string path;
  const std::string* text = nullptr;
  size_t pos = 0;
  int line_no = 0;
  std::string_view line;
  size_t col = 0;

  [[noreturn]] void fail(const std::string& problem) const {
    throw CheckpointError(path + ":" + std::to_string(line_no) + ": " + problem);
  }
  bool next() {
    while (pos < text->size()) {
      const size_t end = text->find('\n', pos);
      if (end == std::string::npos) {
        ++line_no;
        fail("the last line has no end (cut short?)");
      }
      line = std::string_view(*text).substr(pos, end - pos);
      pos = end + 1;
      ++line_no;
      col = 0;
      if (!line.empty()) return true;
    }
    return false;
  }
  size_t remaining() const { return line.size() - col; }
  bool at_end() {
    while (col < line.size() && line[col] == ' ') ++col;
    return col == line.size();
  }
  std::string word(const std::string& what) {
    if (at_end()) fail("expected " + what);
    const size_t start = col;
    while (col < line.size() && line[col] != ' ') ++col;
    return std::string(line.substr(start, col - start));
  }
  std::string rest() {
    at_end();
    const std::string r(line.substr(col));
    col = line.size();
    return r;
  }
  long long integer(const std::string& what) {
    const std::string w = word(what);
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(w.c_str(), &end, 10);
    if (errno || *end || end == w.c_str()) fail(what + ": not an integer: '" + w + "'");
    return v;
  }
  double number(const std::string& what) {
    const std::string w = word("a value of " + what);
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (*end || end == w.c_str()) fail(what + ": not a number: '" + w + "'");
    if (!std::isfinite(v)) fail(what + ": a value is not finite ('" + w + "')");
    return v;
  }
  void finish(const std::string& what) {
    if (!at_end()) fail(what + ": unexpected '" + std::string(line.substr(col)) + "' at the end of the line");
  }
};

}  // namespace

void Checkpoint::put_integer(const std::string& name, long long v) {
  check_name(name);
  integers_[name] = v;
}

void Checkpoint::put_rng(const std::string& name, const std::mt19937_64& rng) {
  check_name(name);
  std::ostringstream o;
  o << rng;
  rngs_[name] = o.str();
}

void Checkpoint::put_matrix(const std::string& name, const Eigen::MatrixXd& M) {
  check_name(name);
  if (!M.allFinite()) throw CheckpointError("checkpoint matrix '" + name + "': a value is not finite");
  matrices_[name] = M;
}

bool Checkpoint::has(const std::string& name) const {
  return integers_.count(name) || rngs_.count(name) || matrices_.count(name);
}

void Checkpoint::fail(const std::string& what) const {
  throw CheckpointError((source.empty() ? std::string("checkpoint") : source) + ": " + what);
}

long long Checkpoint::integer(const std::string& name) const {
  const auto it = integers_.find(name);
  if (it == integers_.end()) fail("has no integer '" + name + "'");
  return it->second;
}

std::mt19937_64 Checkpoint::rng(const std::string& name) const {
  const auto it = rngs_.find(name);
  if (it == rngs_.end()) fail("has no random-number state '" + name + "'");
  std::istringstream in(it->second);
  std::mt19937_64 r;
  in >> r;
  return r;  // checked when read (read_checkpoint) or made (put_rng)
}

const Eigen::MatrixXd& Checkpoint::matrix(const std::string& name) const {
  const auto it = matrices_.find(name);
  if (it == matrices_.end()) fail("has no matrix '" + name + "'");
  return it->second;
}

const Eigen::MatrixXd& Checkpoint::matrix(const std::string& name, Eigen::Index rows, Eigen::Index cols) const {
  const Eigen::MatrixXd& M = matrix(name);
  if (M.rows() != rows || M.cols() != cols)
    fail("matrix '" + name + "' is " + std::to_string(M.rows()) + " x " + std::to_string(M.cols()) + ", this run needs " +
         std::to_string(rows) + " x " + std::to_string(cols));
  return M;
}

std::string checkpoint_key(const std::vector<std::string>& fields) {
  std::uint64_t h = AppendLog::kEmptyHash;
  for (const auto& f : fields) {
    h = AppendLog::extend(h, f);
    h ^= 0xff;  // field separator
    h *= 1099511628211ull;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, h);
  return buf;
}

std::string file_bytes(const std::string& path) {
  if (path.empty()) return "";
  return read_whole_file(path, "the experiment file (for the checkpoints' content key)");
}

void write_file_atomically(const std::string& path, const std::string& text) {
  if (const std::string why = write_file_atomically_or_why(path, text); !why.empty()) throw CheckpointError(why);
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  std::string o;
  o.reserve(4096);
  const auto line = [&o](const std::string& s) {
    o += s;
    o += '\n';
  };
  const auto& h = c.header;
  for (const std::string* s : {&h.task, &h.key, &h.part}) check_name(*s);
  line(std::string(kMagic) + ' ' + std::to_string(kVersion));
  line("task " + h.task);
  line("key " + h.key);
  line("part " + h.part);
  line("seed " + std::to_string(h.seed));
  line("block " + std::to_string(h.block));
  long long records = 0;
  for (const auto& [name, v] : c.integers()) {
    line("integer " + name + ' ' + std::to_string(v));
    ++records;
  }
  for (const auto& [name, text] : c.rngs()) {
    line("rng " + name + ' ' + text);
    ++records;
  }
  for (const auto& [name, M] : c.matrices()) {
    o += "matrix " + name + ' ' + std::to_string(M.rows()) + ' ' + std::to_string(M.cols());
    for (Eigen::Index i = 0; i < M.size(); ++i) {
      o += ' ';
      o += hex_float(M.data()[i]);
    }
    o += '\n';
    ++records;
  }
  line("end " + std::to_string(records));
  write_file_atomically(path, o);
}

Checkpoint read_checkpoint(const std::string& path, const CheckpointHeader& expected) {
  const std::string text = read_whole_file(path, "a checkpoint");
  Reader r;
  r.path = path;
  r.text = &text;
  if (!r.next() || r.word("the header") != kMagic) r.fail(std::string("not a checkpoint (no '") + kMagic + "' header)");
  if (const long long v = r.integer("the version"); v != kVersion)
    r.fail("checkpoint format version " + std::to_string(v) + ", this build reads version " + std::to_string(kVersion));
  const auto field = [&](const char* key) {
    if (!r.next() || r.word(key) != key) r.fail(std::string("expected '") + key + "'");
    std::string v = r.word(key);
    r.finish(key);
    return v;
  };
  Checkpoint c;
  c.source = path;
  c.header.task = field("task");
  if (c.header.task != expected.task) r.fail("a checkpoint of task '" + c.header.task + "', this run is task '" + expected.task + "'");
  c.header.key = field("key");
  if (c.header.key != expected.key)
    r.fail("content key " + c.header.key + ", this run's is " + expected.key +
           " (the experiment file or the run's options differ from the run that wrote it)");
  c.header.part = field("part");
  if (c.header.part != expected.part) r.fail("a checkpoint of '" + c.header.part + "', expected one of '" + expected.part + "'");
  const std::string seed = field("seed");
  if (seed != std::to_string(expected.seed)) r.fail("a checkpoint of seed " + seed + ", expected seed " + std::to_string(expected.seed));
  c.header.seed = expected.seed;
  {
    const std::string b = field("block");
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(b.c_str(), &end, 10);
    if (errno || *end || end == b.c_str() || v < 0 || v > 1000000) r.fail("block: not a count of blocks: '" + b + "'");
    c.header.block = static_cast<int>(v);
  }
  long long records = 0;
  bool ended = false;
  while (r.next()) {
    const std::string kind = r.word("a record");
    if (kind == "end") {
      const long long n = r.integer("the record count");
      r.finish("end");
      if (n != records) r.fail("the file says " + std::to_string(n) + " records, it has " + std::to_string(records));
      ended = true;
      break;
    }
    if (++records > kMaxRecords) r.fail("more than " + std::to_string(kMaxRecords) + " records");
    const std::string name = r.word("a name");
    if (c.has(name)) r.fail("'" + name + "' appears twice");
    if (kind == "integer") {
      c.integers_[name] = r.integer(name);
      r.finish(name);
    } else if (kind == "rng") {
      std::istringstream in(r.rest());
      std::mt19937_64 g;
      in >> g;
      std::string extra;
      if (in.fail() || (in >> extra)) r.fail(name + ": not a std::mt19937_64 state");
      std::ostringstream o;
      o << g;
      c.rngs_[name] = o.str();
    } else if (kind == "matrix") {
      const long long rows = r.integer(name + " rows"), cols = r.integer(name + " cols");
      // Every value takes at least two characters ("0 "): a size beyond the
      // line's own length is a corrupt file, refused before allocating.
      if (rows < 0 || cols < 0 || rows > kMaxEntries || cols > kMaxEntries || rows * cols > kMaxEntries ||
          static_cast<unsigned long long>(rows * cols) > r.remaining() / 2 + 1)
        r.fail(name + ": " + std::to_string(rows) + " x " + std::to_string(cols) + " is out of range for this line");
      Eigen::MatrixXd M(rows, cols);
      for (long long i = 0; i < rows * cols; ++i) M.data()[i] = r.number(name);
      r.finish(name + " (more values than " + std::to_string(rows) + " x " + std::to_string(cols) + ")");
      c.matrices_[name] = std::move(M);
    } else {
      r.fail("unknown record '" + kind + "'");
    }
  }
  if (!ended) r.fail("the file ends without 'end' (cut short?)");
  if (r.next()) r.fail("more after 'end'");
  return c;
}

// ---- the append-only log ----

std::uint64_t AppendLog::extend(std::uint64_t h, std::string_view text) {
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

AppendLog::~AppendLog() {
  if (fd_ >= 0) ::close(fd_);
}

void AppendLog::open(const std::string& path, std::uint64_t keep_bytes, std::uint64_t keep_hash) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  path_ = path;
  if (keep_bytes) read_log_prefix(path, keep_bytes, keep_hash);  // throws unless the prefix is the checkpoint's
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (keep_bytes ? 0 : O_TRUNC), 0644);
  if (fd < 0) throw CheckpointError(path + ": cannot write the log: " + std::strerror(errno));
  if (::ftruncate(fd, static_cast<off_t>(keep_bytes)) != 0 || ::lseek(fd, 0, SEEK_END) < 0) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    throw CheckpointError(path + ": cannot cut the log to its checkpoint: " + err);
  }
  fd_ = fd;
  bytes_ = keep_bytes;
  hash_ = keep_hash;
}

void AppendLog::append(const std::string& text) {
  if (fd_ < 0) throw CheckpointError("a log that is not open");
  if (const int err = write_all(fd_, text)) throw CheckpointError(path_ + ": write failed: " + std::strerror(err));
  bytes_ += text.size();
  hash_ = extend(hash_, text);
}

void AppendLog::sync() {
  if (fd_ < 0) throw CheckpointError("a log that is not open");
  if (::fsync(fd_) != 0) throw CheckpointError(path_ + ": fsync failed: " + std::strerror(errno));
}

int AppendLog::dup_fd() const {
  const int fd = fd_ >= 0 ? ::fcntl(fd_, F_DUPFD_CLOEXEC, 0) : -1;
  if (fd < 0) throw CheckpointError(path_ + ": cannot duplicate the log's descriptor: " + std::strerror(errno));
  return fd;
}

void AppendLog::fsync_and_close(int fd, const std::string& path) {
  const int rc = ::fsync(fd);
  const std::string err = rc ? std::strerror(errno) : "";
  ::close(fd);
  if (rc) throw CheckpointError(path + ": fsync failed: " + err);
}

void AppendLog::fsync_and_close(const std::vector<std::pair<int, std::string>>& fds) {
  std::string failed;
  for (const auto& [fd, path] : fds) {
    try {
      fsync_and_close(fd, path);
    } catch (const CheckpointError& e) {
      if (failed.empty()) failed = e.what();
    }
  }
  if (!failed.empty()) throw CheckpointError(failed);
}

// ---- the background writer ----

CheckpointWriter& CheckpointWriter::instance() {
  static CheckpointWriter w;
  return w;
}

void CheckpointWriter::post(std::function<void()> job) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
  room_.wait(lock, [this] { return jobs_.size() < kMaxQueued; });
  jobs_.push_back(std::move(job));
  wake_.notify_one();
}

void CheckpointWriter::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this] { return jobs_.empty() && !busy_; });
}

void CheckpointWriter::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
    if (jobs_.empty()) return;  // stop_ and nothing left
    std::function<void()> job = std::move(jobs_.front());
    jobs_.pop_front();
    room_.notify_all();
    busy_ = true;
    lock.unlock();
    try {
      job();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "checkpoint: %s\n", e.what());
    }
    lock.lock();
    busy_ = false;
    if (jobs_.empty()) idle_.notify_all();
  }
}

CheckpointWriter::~CheckpointWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    wake_.notify_one();
  }
  if (thread_.joinable()) thread_.join();
}

std::string read_log_prefix(const std::string& path, std::uint64_t bytes, std::uint64_t hash) {
  std::string text = read_whole_file(path, "a checkpoint's log");
  if (text.size() < bytes)
    throw CheckpointError(path + ": " + std::to_string(text.size()) + " bytes, its checkpoint needs the first " + std::to_string(bytes));
  text.resize(bytes);
  if (AppendLog::extend(AppendLog::kEmptyHash, text) != hash)
    throw CheckpointError(path + ": the first " + std::to_string(bytes) + " bytes are not the ones its checkpoint recorded (hash differs)");
  return text;
}

void put_log_cut(Checkpoint& c, const std::string& name, const AppendLog& log) {
  c.put_integer(name + "_bytes", static_cast<long long>(log.bytes()));
  c.put_integer(name + "_hash", static_cast<long long>(log.hash()));
}

namespace {
std::pair<std::uint64_t, std::uint64_t> log_cut(const Checkpoint& c, const std::string& name) {
  const long long bytes = c.integer(name + "_bytes");
  if (bytes < 0) c.fail(name + "_bytes " + std::to_string(bytes) + " is negative");
  return {static_cast<std::uint64_t>(bytes), static_cast<std::uint64_t>(c.integer(name + "_hash"))};
}
}  // namespace

std::vector<std::vector<double>> logged_rows(const Checkpoint& c, const std::string& name, const std::string& path, size_t width) {
  const auto [bytes, hash] = log_cut(c, name);
  return parse_rows(read_log_prefix(path, bytes, hash), path, width);
}

void reopen_log(AppendLog& log, const Checkpoint& c, const std::string& name, const std::string& path) {
  const auto [bytes, hash] = log_cut(c, name);
  log.open(path, bytes, hash);
}

std::vector<std::vector<double>> rejoin_log(AppendLog& log, const Checkpoint* c, const std::string& name, const std::string& path,
                                            size_t width) {
  std::error_code ec;
  std::string text = c || std::filesystem::exists(path, ec) ? read_whole_file(path, "a rejoin's log") : std::string();
  text.resize(text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);  // whole rows only
  if (c) {
    const auto [bytes, hash] = log_cut(*c, name);
    if (text.size() < bytes || AppendLog::extend(AppendLog::kEmptyHash, text.substr(0, bytes)) != hash)
      throw CheckpointError(path + ": does not begin with the rows its checkpoint recorded (" + std::to_string(bytes) + " bytes)");
  }
  std::vector<std::vector<double>> rows = parse_rows(text, path, width);
  log.open(path, text.size(), AppendLog::extend(AppendLog::kEmptyHash, text));
  return rows;
}

std::string format_row(const std::vector<double>& row) {
  std::string o;
  for (size_t i = 0; i < row.size(); ++i) {
    if (i) o += ' ';
    o += hex_float(row[i]);
  }
  o += '\n';
  return o;
}

std::vector<std::vector<double>> parse_rows(const std::string& text, const std::string& path, size_t width) {
  Reader r;
  r.path = path;
  r.text = &text;
  std::vector<std::vector<double>> rows;
  while (r.next()) {
    std::vector<double> row(width);
    for (size_t i = 0; i < width; ++i) row[i] = r.number("row " + std::to_string(rows.size() + 1));
    r.finish("row " + std::to_string(rows.size() + 1) + " (more than " + std::to_string(width) + " values)");
    rows.push_back(std::move(row));
  }
  return rows;
}

// ---- the core's learned parts ----

void put_bank(Checkpoint& c, const std::string& prefix, const LocalModelBank& bank) {
  c.put_integer(prefix + ".modules", bank.modules());
  for (int m = 0; m < bank.modules(); ++m) {
    const LocalModelBank::ModuleState s = bank.module_state(m);
    const std::string p = prefix + "." + std::to_string(m) + ".";
    c.put_matrix(p + "centre", s.centre);
    c.put_matrix(p + "covariance", s.covariance);
    c.put_matrix(p + "W", s.W);
    c.put_matrix(p + "Szz", s.Szz);
    c.put_matrix(p + "Syz", s.Syz);
  }
}

void restore_bank(const Checkpoint& c, const std::string& prefix, LocalModelBank& bank) {
  if (const long long n = c.integer(prefix + ".modules"); n != bank.modules())
    c.fail("'" + prefix + "' has " + std::to_string(n) + " modules, this run's bank " + std::to_string(bank.modules()));
  LocalModelBank staged = bank;
  for (int m = 0; m < bank.modules(); ++m) {
    const std::string p = prefix + "." + std::to_string(m) + ".";
    LocalModelBank::ModuleState s;
    const Eigen::MatrixXd& centre = c.matrix(p + "centre");
    if (centre.cols() != 1) c.fail("'" + p + "centre' is not a column");
    s.centre = centre;
    s.covariance = c.matrix(p + "covariance");
    s.W = c.matrix(p + "W");
    s.Szz = c.matrix(p + "Szz");
    s.Syz = c.matrix(p + "Syz");
    try {
      staged.set_module_state(m, s);
    } catch (const std::invalid_argument& e) {
      c.fail("'" + prefix + "', module " + std::to_string(m) + ": " + e.what());
    }
  }
  bank = std::move(staged);
}

void put_model(Checkpoint& c, const std::string& prefix, const std::vector<Eigen::MatrixXd>& W) {
  c.put_integer(prefix + ".modules", static_cast<long long>(W.size()));
  for (size_t k = 0; k < W.size(); ++k) c.put_matrix(prefix + "." + std::to_string(k) + ".W", W[k]);
}

std::vector<Eigen::MatrixXd> get_model(const Checkpoint& c, const std::string& prefix) {
  const long long n = c.integer(prefix + ".modules");
  if (n < 0 || n > 4096) c.fail("'" + prefix + "': " + std::to_string(n) + " modules is out of range");
  std::vector<Eigen::MatrixXd> W;
  for (long long k = 0; k < n; ++k) W.push_back(c.matrix(prefix + "." + std::to_string(k) + ".W"));
  return W;
}

std::uint64_t derived_modules_fingerprint(const LqrModuleBank& bank) {
  std::uint64_t h = AppendLog::kEmptyHash;
  const auto add = [&h](const Eigen::MatrixXd& M) {
    h = AppendLog::extend(h, std::to_string(M.rows()) + 'x' + std::to_string(M.cols()));
    for (Eigen::Index i = 0; i < M.size(); ++i) h = AppendLog::extend(h, ' ' + hex_float(M.data()[i]));
  };
  for (int k = 0; k < bank.modules(); ++k) {
    const LqrModule& m = bank.module(k);
    h = AppendLog::extend(h, "module " + std::to_string(m.reward) + ' ' + std::to_string(m.forward) + ' ' + hex_float(m.tau) + ' ' +
                                 hex_float(m.value.v));
    add(m.value.P);
    add(m.value.p);
    add(m.B);
  }
  return h;
}

namespace {
const LqrModuleBank* derived_bank(const ValueModules& rl) {
  const auto* lqr = dynamic_cast<const LqrValueModules*>(&rl);
  return lqr ? &lqr->bank() : nullptr;
}
}  // namespace

void put_value_modules(Checkpoint& c, const std::string& prefix, const ValueModules& rl) {
  put_model(c, prefix, rl.learned_model());
  if (const LqrModuleBank* bank = derived_bank(rl))
    c.put_integer(prefix + ".derived", static_cast<long long>(derived_modules_fingerprint(*bank)));
}

void restore_value_modules(const Checkpoint& c, const std::string& prefix, ValueModules& rl) {
  const LqrModuleBank* bank = derived_bank(rl);
  if (bank && !c.has(prefix + ".derived"))
    c.fail("'" + prefix + "' holds learned value modules, this run's are derived (LQR)");
  if (!bank && c.has(prefix + ".derived"))
    c.fail("'" + prefix + "' holds derived (LQR) value modules, this run's are learned");
  if (bank && static_cast<std::uint64_t>(c.integer(prefix + ".derived")) != derived_modules_fingerprint(*bank))
    c.fail("'" + prefix + "': this run's LQR-derived value modules differ from the checkpoint's (derived from other reward "
           "or forward modules, or by another build)");
  try {
    rl.set_learned_model(get_model(c, prefix));  // checks every module before it changes one
  } catch (const std::invalid_argument& e) {
    c.fail("'" + prefix + "': " + e.what());
  }
}

void put_arbiter(Checkpoint& c, const std::string& prefix, const Arbiter& a) {
  c.put_matrix(prefix + ".counts", a.counts());
  c.put_matrix(prefix + ".low_passed_error", a.low_passed_error());
}

void restore_arbiter(const Checkpoint& c, const std::string& prefix, Arbiter& a) {
  Arbiter staged = a;
  try {
    staged.set_counts(c.matrix(prefix + ".counts"));
    staged.set_low_passed_error(c.matrix(prefix + ".low_passed_error", a.modules(), 1));
  } catch (const std::invalid_argument& e) {
    c.fail("'" + prefix + "': " + e.what());
  }
  a = std::move(staged);
}

void put_learner(Checkpoint& c, const std::string& prefix, const MosaicMrLearner& learner) {
  put_bank(c, prefix + ".reward", learner.reward().bank());
  put_bank(c, prefix + ".forward", learner.forward().bank());
  put_value_modules(c, prefix + ".rl", learner.rl());
  put_arbiter(c, prefix + ".arbiter", learner.arbiter());
}

void restore_learner(const Checkpoint& c, const std::string& prefix, MosaicMrLearner& learner) {
  // The banks and the arbiter are staged on copies; the value modules check
  // every part before changing one, and go last. Nothing changes unless all fit.
  LocalModelBank reward = learner.reward().bank(), forward = learner.forward().bank();
  Arbiter arbiter = learner.arbiter();
  restore_bank(c, prefix + ".reward", reward);
  restore_bank(c, prefix + ".forward", forward);
  restore_arbiter(c, prefix + ".arbiter", arbiter);
  restore_value_modules(c, prefix + ".rl", learner.rl_for_restore());
  learner.reward_for_restore().bank_for_test() = std::move(reward);
  learner.forward_for_restore().bank_for_test() = std::move(forward);
  learner.arbiter_for_restore() = std::move(arbiter);
}

// ---- a library runner's seeds ----

void discard_failed_run(const SeedCheckpointing& how) {
  CheckpointWriter::instance().drain();
  if (how.resume || how.every <= 0) return;
  std::error_code ec;
  fs::remove_all(how.dir, ec);
}

void check_seed_checkpoints(const SeedCheckpointing& how, const std::string& task, int first_seed, int seeds) {
  if (!how.resume) return;
  for (int s = first_seed; s < first_seed + seeds; ++s)
    if (const std::string path = seed_checkpoint_path(how.dir, s); fs::exists(path)) read_checkpoint(path, {task, how.key, "seed", s, 0});
}

std::string seed_checkpoint_path(const std::string& dir, int seed) { return dir + "/seed_" + std::to_string(seed) + ".ckpt"; }
std::string seed_log_path(const std::string& dir, int seed, const std::string& log) {
  return dir + "/seed_" + std::to_string(seed) + "." + log;
}

SeedCheckpoint::SeedCheckpoint(const SeedCheckpointing* how, const std::string& task, int seed, std::vector<std::string> logs)
    : how_(how), expected_{task, how ? how->key : "", "seed", seed, 0}, names_(std::move(logs)), logs_(names_.size()) {}

std::optional<Checkpoint> SeedCheckpoint::resumed(int blocks) const {
  if (!how_ || !how_->resume || !fs::exists(seed_checkpoint_path(how_->dir, expected_.seed))) return std::nullopt;
  Checkpoint c = read_checkpoint(seed_checkpoint_path(how_->dir, expected_.seed), expected_);
  if (c.header.block > blocks) c.fail("block " + std::to_string(c.header.block) + " is beyond this run's " + std::to_string(blocks));
  return c;
}

std::vector<std::vector<double>> SeedCheckpoint::rows(const Checkpoint& c, size_t i, size_t width) const {
  return logged_rows(c, names_.at(i), seed_log_path(how_->dir, expected_.seed, names_.at(i)), width);
}

void SeedCheckpoint::continue_logs(const Checkpoint& c) {
  for (size_t i = 0; i < logs_.size(); ++i) reopen_log(logs_[i], c, names_[i], seed_log_path(how_->dir, expected_.seed, names_[i]));
}

void SeedCheckpoint::start() {
  if (!how_ || how_->every <= 0) return;
  for (size_t i = 0; i < logs_.size(); ++i) logs_[i].open(seed_log_path(how_->dir, expected_.seed, names_[i]));
}

void SeedCheckpoint::write(Checkpoint c, int block) {
  c.header = expected_;
  c.header.block = block;
  std::vector<std::pair<int, std::string>> logs;  // duplicated descriptors, fsynced by the writer
  for (size_t i = 0; i < logs_.size(); ++i) {
    put_log_cut(c, names_[i], logs_[i]);
    logs.emplace_back(logs_[i].dup_fd(), logs_[i].path());
  }
  CheckpointWriter::instance().post([logs = std::move(logs), path = seed_checkpoint_path(how_->dir, expected_.seed), c = std::move(c)] {
    AppendLog::fsync_and_close(logs);
    write_checkpoint(path, c);
  });
}

}  // namespace mosaic
