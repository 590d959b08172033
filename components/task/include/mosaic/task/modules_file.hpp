// Pretrained modules as an artefact: one seed's learned reward and forward
// modules (and the task's named extras, e.g. Figure 3's responsibility
// tables) in a versioned text file, written once and loaded by every process
// that needs them, so no process re-runs the EM another already ran.
//
// Format "mosaic-modules 1", one record per line; every number is written in
// hexadecimal floating point (printf %a), so a file round-trips bit for bit:
//   mosaic-modules 1
//   task pendulum
//   key 9f3c...                     content key (modules_key)
//   seed 3
//   bank reward 4                   name, modules
//   state 0 centre 1 1 0x1.9p-1     module, part, rows, cols, values (column-major)
//   ...
//   matrix reward_responsibility 2 4 ...
//   end
// Reading checks the version, task, key, seed, every shape against the bank
// it fills and every value's finiteness before it changes anything: a file
// that does not fit is an error naming the file, the line and the mismatch,
// and nothing is half-loaded.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "mosaic/core/local_model_bank.hpp"

namespace mosaic {

struct ModulesFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ModulesHeader {
  std::string task;
  std::string key;  // modules_key(...)
  int seed = 0;
};

/// A 64-bit FNV-1a content key, in hex, of everything the modules depend on:
/// the task, the experiment file's bytes, the pretraining amounts (as text) and
/// the seed. Throws ModulesFileError naming the experiment file if it cannot be read.
std::string modules_key(const std::string& task, const std::string& experiment_file, const std::string& amounts, int seed);

struct NamedBank {
  std::string name;
  LocalModelBank* bank;
};
struct NamedConstBank {
  std::string name;
  const LocalModelBank* bank;
};

/// Writes atomically (a temporary file beside `path`, fsync, rename).
void write_modules_file(const std::string& path, const ModulesHeader& header, const std::vector<NamedConstBank>& banks,
                        const std::map<std::string, Eigen::MatrixXd>& extras);

/// Fills `banks` (constructed with the run's parameters) from the file and
/// returns its extras; `expected` must match the file's header.
std::map<std::string, Eigen::MatrixXd> read_modules_file(const std::string& path, const ModulesHeader& expected,
                                                         const std::vector<NamedBank>& banks);

/// The folder of pretrained-module files: $MOSAIC_MODULES_DIR if set (empty:
/// none, every process pretrains for itself), else $XDG_CACHE_HOME/mosaic-mr/modules,
/// else $HOME/.cache/mosaic-mr/modules; "" when none can be had.
std::string modules_dir();

/// $MOSAIC_MODULES=require: every process must find its modules' file (made
/// by an earlier run, or copied onto this host); a missing one is an error
/// naming the file. Unset or "make": a missing file is made by the first
/// process that needs it. Anything else is an error.
bool modules_required();

/// Runs `make` at most once per path across the processes of this host: under
/// an exclusive lock on `path`.lock, loads the file with `load` when it exists,
/// else (unless modules_required(): then ModulesFileError naming the file)
/// calls `make` and then `save`. Returns true when the file was loaded.
bool load_or_make(const std::string& path, const std::function<void()>& load, const std::function<void()>& make,
                  const std::function<void()>& save);

}  // namespace mosaic
