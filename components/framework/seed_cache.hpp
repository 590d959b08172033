// A process's cache of per-seed values that are deterministic in their key
// (a seed's pretrained modules): the components of one process share one
// computation. Values are computed outside the lock, so several seeds can be
// computed at once; `compute_all` does that on every core.
#pragma once

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace mosaic {

template <class Key, class Value>
class SeedCache {
 public:
  /// The value for `key`, made by `make()` the first time. References stay
  /// valid for the life of the process (entries are never removed).
  template <class Make>
  const Value& get(const Key& key, Make&& make) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = values_.find(key);
      if (it != values_.end()) return it->second;
    }
    Value v = make();  // outside the lock: other seeds in parallel
    std::lock_guard<std::mutex> lock(mutex_);
    return values_.emplace(key, std::move(v)).first->second;  // a racing twin made the same value
  }

  /// Makes every missing key's value, one thread per core at most.
  template <class Make>
  void compute_all(const std::vector<Key>& keys, Make&& make) {
    std::vector<Key> todo;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const Key& k : keys)
        if (!values_.count(k)) todo.push_back(k);
    }
    std::atomic<size_t> next{0};
    const unsigned n = std::min<unsigned>(static_cast<unsigned>(todo.size()), std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> workers;
    for (unsigned t = 0; t < n; ++t)
      workers.emplace_back([&] {
        for (size_t i; (i = next.fetch_add(1)) < todo.size();) get(todo[i], [&] { return make(todo[i]); });
      });
    for (auto& w : workers) w.join();
  }

 private:
  std::mutex mutex_;
  std::map<Key, Value> values_;
};

}  // namespace mosaic
