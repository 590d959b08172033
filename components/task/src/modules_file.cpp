#include "mosaic/task/modules_file.hpp"

#include "mosaic/task/durable_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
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

constexpr const char* kMagic = "mosaic-modules";
constexpr int kVersion = 1;
/// No matrix in a modules file is larger (a bank's p, q <= 16; extras are
/// responsibility tables): a bound checked before anything is allocated.
constexpr long kMaxEntries = 1 << 16;

void put(std::ostream& o, const Eigen::MatrixXd& M) {
  o << ' ' << M.rows() << ' ' << M.cols();
  for (Eigen::Index i = 0; i < M.size(); ++i) o << ' ' << hex_float(M.data()[i]);
}

struct Reader {
  std::string path;
  std::istringstream in;
  int line_no = 0;
  std::string line;
  std::istringstream words;

  [[noreturn]] void fail(const std::string& problem) const {
    throw ModulesFileError(path + ":" + std::to_string(line_no) + ": " + problem);
  }
  bool next() {
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty()) continue;
      words.clear();
      words.str(line);
      return true;
    }
    return false;
  }
  std::string word(const char* what) {
    std::string w;
    if (!(words >> w)) fail(std::string("expected ") + what);
    return w;
  }
  long integer(const char* what) {
    const std::string w = word(what);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(w.c_str(), &end, 10);
    if (errno || *end || end == w.c_str()) fail(std::string(what) + ": not an integer: '" + w + "'");
    return v;
  }
  Eigen::MatrixXd matrix(const std::string& what) {
    const long r = integer("rows"), c = integer("cols");
    if (r < 0 || c < 0 || r * c > kMaxEntries) fail(what + ": " + std::to_string(r) + " x " + std::to_string(c) + " is out of range");
    Eigen::MatrixXd M(r, c);
    for (long i = 0; i < r * c; ++i) {
      const std::string w = word("a value");
      char* end = nullptr;
      const double v = std::strtod(w.c_str(), &end);
      if (*end || end == w.c_str()) fail(what + ": not a number: '" + w + "'");
      if (!std::isfinite(v)) fail(what + ": a value is not finite");
      M.data()[i] = v;
    }
    std::string extra;
    if (words >> extra) fail(what + ": more values than " + std::to_string(r) + " x " + std::to_string(c));
    return M;
  }
};

}  // namespace

std::string modules_key(const std::string& task, const std::string& experiment_file, const std::string& amounts, int seed) {
  std::ifstream f(experiment_file, std::ios::binary);
  if (!f) throw ModulesFileError(experiment_file + ": cannot read the experiment file for the modules' content key");
  std::ostringstream bytes;
  bytes << f.rdbuf();
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  const auto mix = [&h](const std::string& s) {
    for (unsigned char ch : s) {
      h ^= ch;
      h *= 1099511628211ull;
    }
    h ^= 0xff;  // field separator
    h *= 1099511628211ull;
  };
  mix(task);
  mix(bytes.str());
  mix(amounts);
  mix(std::to_string(seed));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, h);
  return buf;
}

void write_modules_file(const std::string& path, const ModulesHeader& header, const std::vector<NamedConstBank>& banks,
                        const std::map<std::string, Eigen::MatrixXd>& extras) {
  std::ostringstream o;
  o << kMagic << ' ' << kVersion << "\ntask " << header.task << "\nkey " << header.key << "\nseed " << header.seed << '\n';
  for (const auto& [name, bank] : banks) {
    o << "bank " << name << ' ' << bank->modules() << '\n';
    for (int m = 0; m < bank->modules(); ++m) {
      const LocalModelBank::ModuleState s = bank->module_state(m);
      const std::pair<const char*, const Eigen::MatrixXd*> parts[] = {
          {"centre", nullptr}, {"covariance", &s.covariance}, {"W", &s.W}, {"Szz", &s.Szz}, {"Syz", &s.Syz}};
      for (const auto& [part, M] : parts) {
        o << "state " << m << ' ' << part;
        if (M) put(o, *M);
        else put(o, s.centre);
        o << '\n';
      }
    }
  }
  for (const auto& [name, M] : extras) {
    o << "matrix " << name;
    put(o, M);
    o << '\n';
  }
  o << "end\n";
  if (const std::string why = write_file_atomically_or_why(path, o.str()); !why.empty()) throw ModulesFileError(why);
}

std::map<std::string, Eigen::MatrixXd> read_modules_file(const std::string& path, const ModulesHeader& expected,
                                                         const std::vector<NamedBank>& banks) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ModulesFileError(path + ": cannot read the pretrained modules: " + std::strerror(errno));
  Reader r;
  r.path = path;
  {
    std::ostringstream all;
    all << f.rdbuf();
    r.in.str(all.str());
  }
  // Parse everything into staging first: nothing reaches a bank unless the whole file fits.
  if (!r.next() || r.word("the header") != kMagic) r.fail(std::string("not a modules file (no '") + kMagic + "' header)");
  if (const long v = r.integer("the version"); v != kVersion)
    r.fail("format version " + std::to_string(v) + ", this build reads version " + std::to_string(kVersion));
  const auto field = [&](const char* key) {
    if (!r.next() || r.word(key) != key) r.fail(std::string("expected '") + key + "'");
    return r.word(key);
  };
  const std::string task = field("task"), key = field("key"), seed = field("seed");
  if (task != expected.task) r.fail("modules of task '" + task + "', this run is task '" + expected.task + "'");
  if (seed != std::to_string(expected.seed)) r.fail("modules of seed " + seed + ", this run needs seed " + std::to_string(expected.seed));
  if (key != expected.key)
    r.fail("content key " + key + ", this run's is " + expected.key +
           " (the experiment file or the pretraining amounts differ from the ones the file was made with)");
  std::map<std::string, std::vector<LocalModelBank::ModuleState>> staged;
  std::map<std::string, Eigen::MatrixXd> extras;
  std::vector<LocalModelBank::ModuleState>* current = nullptr;
  LocalModelBank* current_bank = nullptr;
  bool ended = false;
  while (r.next()) {
    const std::string kind = r.word("a record");
    if (kind == "end") {
      ended = true;
      break;
    } else if (kind == "bank") {
      const std::string name = r.word("a bank name");
      const long n = r.integer("modules");
      current_bank = nullptr;
      for (const auto& b : banks)
        if (b.name == name) current_bank = b.bank;
      if (!current_bank) r.fail("bank '" + name + "' is not one this run loads");
      if (n != current_bank->modules())
        r.fail("bank '" + name + "' has " + std::to_string(n) + " modules, this run's has " + std::to_string(current_bank->modules()));
      current = &staged[name];
      current->assign(static_cast<size_t>(n), {});
    } else if (kind == "state") {
      if (!current) r.fail("a module state before any bank");
      const long m = r.integer("module");
      if (m < 0 || m >= static_cast<long>(current->size())) r.fail("module " + std::to_string(m) + " is not in the bank");
      const std::string part = r.word("a part");
      LocalModelBank::ModuleState& s = (*current)[static_cast<size_t>(m)];
      Eigen::MatrixXd M = r.matrix(part);
      if (part == "centre") {
        if (M.cols() != 1) r.fail("centre: a column, not " + std::to_string(M.rows()) + " x " + std::to_string(M.cols()));
        s.centre = M;
      }
      else if (part == "covariance") s.covariance = M;
      else if (part == "W") s.W = M;
      else if (part == "Szz") s.Szz = M;
      else if (part == "Syz") s.Syz = M;
      else r.fail("unknown part '" + part + "'");
    } else if (kind == "matrix") {
      const std::string name = r.word("a name");
      extras[name] = r.matrix(name);
    } else {
      r.fail("unknown record '" + kind + "'");
    }
  }
  if (!ended) r.fail("the file ends without 'end' (cut short?)");
  for (const auto& b : banks)
    if (!staged.count(b.name)) throw ModulesFileError(path + ": has no bank '" + b.name + "'");
  // Check every module against its bank on copies, then commit.
  for (const auto& b : banks) {
    LocalModelBank trial = *b.bank;
    const auto& states = staged[b.name];
    for (size_t m = 0; m < states.size(); ++m) {
      try {
        trial.set_module_state(static_cast<int>(m), states[m]);
      } catch (const std::exception& e) {
        throw ModulesFileError(path + ": bank '" + b.name + "', module " + std::to_string(m) + ": " + e.what());
      }
    }
    *b.bank = std::move(trial);
  }
  return extras;
}

std::string modules_dir() {
  if (const char* d = std::getenv("MOSAIC_MODULES_DIR")) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "mosaic-mr" / "modules").string();
  if (const char* h = std::getenv("HOME"); h && *h) return (fs::path(h) / ".cache" / "mosaic-mr" / "modules").string();
  return "";
}

bool modules_required() {
  const char* v = std::getenv("MOSAIC_MODULES");
  if (!v || !*v || std::string(v) == "make") return false;
  if (std::string(v) == "require") return true;
  throw ModulesFileError(std::string("MOSAIC_MODULES: expected make or require, got '") + v + "'");
}

bool load_or_make(const std::string& path, const std::function<void()>& load, const std::function<void()>& make,
                  const std::function<void()>& save) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  if (ec) throw ModulesFileError(fs::path(path).parent_path().string() + ": cannot make the modules folder: " + ec.message());
  const std::string lock_path = path + ".lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw ModulesFileError(lock_path + ": cannot open the lock: " + std::strerror(errno));
  while (::flock(fd, LOCK_EX) != 0)
    if (errno != EINTR) {
      ::close(fd);
      throw ModulesFileError(lock_path + ": cannot lock: " + std::strerror(errno));
    }
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }  // closing drops the lock
  } unlock{fd};
  if (fs::exists(path)) {
    load();
    return true;
  }
  if (modules_required())
    throw ModulesFileError(path + ": no such pretrained-modules file (MOSAIC_MODULES=require: this run's experiment file, "
                                  "pretraining amounts and seed have not been pretrained on this host)");
  make();
  save();
  return false;
}

}  // namespace mosaic
