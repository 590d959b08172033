#include "plugin_manifest.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

namespace mosaic {
namespace fs = std::filesystem;

namespace {

struct Entry {
  fs::path library;
  std::string manifest;  // file:line, for messages
};

struct Manifest {
  std::map<std::string, Entry> by_name[2];
  std::vector<std::string> files;
  std::set<std::string> loaded;  // library paths already dlopen'ed
  std::mutex mutex;
};

fs::path exe_dir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return fs::current_path();
  buf[n] = 0;
  return fs::path(buf).parent_path();
}

void read_manifest(const fs::path& file, Manifest& m) {
  std::ifstream in(file);
  if (!in) return;
  m.files.push_back(file.string());
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    std::istringstream words(line);
    std::string kind, name, library;
    if (!(words >> kind) || kind[0] == '#') continue;
    const std::string where = file.string() + ":" + std::to_string(no);
    if (!(words >> name >> library) || (kind != "component" && kind != "task"))
      throw std::runtime_error(where + ": expected 'component|task NAME LIBRARY', got '" + line + "'");
    auto& table = m.by_name[kind == "task" ? 1 : 0];
    // The first manifest that names a plug-in wins: MOSAIC_COMPONENT_PATH before the build's own.
    table.emplace(name, Entry{file.parent_path() / library, where});
  }
}

Manifest& manifest() {
  static Manifest m;
  static std::once_flag once;
  std::call_once(once, [] {
    std::vector<fs::path> dirs;
    if (const char* p = std::getenv("MOSAIC_COMPONENT_PATH")) {
      std::stringstream ss(p);
      for (std::string d; std::getline(ss, d, ':');)
        if (!d.empty()) dirs.emplace_back(d);
    }
    dirs.push_back(exe_dir() / ".." / "lib");
    for (const auto& d : dirs) read_manifest(d / "mosaic_components.manifest", m);
  });
  return m;
}

const char* word(PluginKind k) { return k == PluginKind::task ? "task" : "plug-in"; }

}  // namespace

std::vector<std::string> known_plugins(PluginKind kind) {
  std::vector<std::string> out;
  for (const auto& [name, e] : manifest().by_name[static_cast<int>(kind)]) out.push_back(name);
  return out;
}

void load_plugin(PluginKind kind, const std::string& name) {
  Manifest& m = manifest();
  const auto& table = m.by_name[static_cast<int>(kind)];
  const auto it = table.find(name);
  if (it == table.end()) {
    std::string known;
    for (const auto& n : known_plugins(kind)) known += (known.empty() ? "" : ", ") + n;
    std::string files;
    for (const auto& f : m.files) files += (files.empty() ? "" : ", ") + f;
    throw std::runtime_error(std::string("unknown ") + word(kind) + " '" + name + "' (known: " +
                             (known.empty() ? "none" : known) + "; manifests read: " +
                             (files.empty() ? "none found beside the executable or in MOSAIC_COMPONENT_PATH" : files) + ")");
  }
  std::lock_guard<std::mutex> lock(m.mutex);
  const std::string lib = it->second.library.lexically_normal().string();
  if (m.loaded.count(lib)) return;
  if (!::dlopen(lib.c_str(), RTLD_NOW | RTLD_LOCAL))
    throw std::runtime_error(std::string("cannot load the library of ") + word(kind) + " '" + name + "' (" +
                             it->second.manifest + "): " + ::dlerror());
  m.loaded.insert(lib);
}

}  // namespace mosaic
