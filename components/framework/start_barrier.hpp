// The start barrier of a multi-process run: no process of a launch starts its
// components until every process of the launch has seen all of its own
// endpoints matched.
//
// Why (the start-up race of the lock-step runs): a process knows only its
// own side of each match. Component::missing_readers() makes the plant wait
// until its State writer sees the learners' readers, and each learner wait
// until its reader sees the plant's writer, but these are two processes: the
// plant could publish State(0) while a learner was still waiting. Fast DDS
// 2.9 reports a writer matched as soon as it has the remote reader's
// discovery data; Cyclone DDS 0.10 (volatile reader) drops samples from a
// Fast DDS writer it has not discovered yet and does not get them back once
// it has. So a learner on Cyclone lost State(0) when the Fast DDS plant's
// discovery was faster than the learner's, and the lock-step run stalled
// from Action(0): a deadline miss (zero torque) on every step, trials unlike
// the library runner's. Measured under two busy loops: with mosaic_dds_probe,
// a Fast DDS writer publishing at its own match lost all 50 samples of a
// topic to a Cyclone reader (matched, with the writer still there) in 3 of
// 10 runs, and none in 10 runs of each other pairing; a mixed-vendor launch
// whose plant printed "ready" before the rl container missed every Action.
//
// The barrier: a process whose components are all matched (from their side)
// publishes Ready on the latched (reliable, transient-local) topic
// rt/<ns>/start_barrier; it starts when it has Ready from every process in
// the launch file. Transient-local readers do get samples written before
// they matched, on both vendors, so the announcements themselves cannot be
// lost that way. Every first sample of a run is written after every reader
// of it has matched its writer.
//
// A second run on the same domain and namespace (issue 14: both stalled from
// step 0, nothing named the other) is found here: each Ready carries the
// announcing instance (process@host:pid, and a random 64-bit instance number
// in `step`), and a Ready for a process name from a second instance, or for
// this process's own name from another instance, is a conflict that the
// container reports naming both before any lock-step sample is written.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "mosaic/bridge/node.hpp"
#include "mosaic/msg/all.hpp"

namespace mosaic {

class StartBarrier {
 public:
  /// `own`: the names this process announces (its process name, or one per
  /// pipeline it runs of a per_pipeline process: launch_file.hpp);
  /// `processes`: every name of the launch (these included). Creates the
  /// barrier's reader and writer on `backend`.
  StartBarrier(std::shared_ptr<bridge::Backend> backend, const std::string& ns, std::vector<std::string> own,
               std::vector<std::string> processes, std::shared_ptr<bridge::Executor> executor);
  /// Says that this process's components are matched (call once): one Ready per own name.
  void announce();
  /// The processes not heard from yet, in launch-file order; empty: start.
  std::vector<std::string> missing() const;
  /// "" or, when another run's processes share this namespace and domain,
  /// which instances announced the same process name.
  std::string conflict() const;

 private:
  void heard(const std::string& process, const std::string& instance, uint64_t number);
  std::vector<std::string> own_;
  std::string where_;  // "@host:pid"; an instance is "<name>@host:pid"
  uint64_t number_;
  std::vector<std::string> processes_;
  mutable std::mutex mutex_;
  std::map<std::string, std::pair<uint64_t, std::string>> ready_;  // process -> (number, instance); executor thread writes
  std::string conflict_;
  bridge::Node node_;
  std::shared_ptr<bridge::Publisher<msg::Action>> pub_;
  std::shared_ptr<bridge::Subscription<msg::Action>> sub_;
};

}  // namespace mosaic
