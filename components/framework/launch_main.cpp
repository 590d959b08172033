// mosaic_launch: starts one mosaic_container per process group of a launch
// YAML, prefixes and collects their output, forwards SIGINT/SIGTERM, and ends
// the run with a non-zero status naming the process if one dies; when that
// process has `restart: on-failure`, restarts the whole run from its last
// checkpoint instead (--resume OUT, with back-off, at most run.restart_limit times);
// when it has `restart: rejoin`, restarts that process alone with --rejoin
// while the others wait for it (framework/journal.hpp; back-off and limit alike).
//
//   mosaic_launch FILE [--dds fastdds|cyclonedds] [--seeds N] [--quick]
//                 [--first-seed N] [--out DIR] [--domain D] [--ns NS] [--ready-timeout S]
//                 [--algorithm A] [--tau T] [--config FILE] [--pipelines J] [--executor E] [--threads N]
//                 [--security DIR] [--observers N] [--learner-step fused|learners|messages]
//
// Each launch runs in a namespace of its own, <run.namespace>_<16 hex digits>
// (the hex of its run id), so two launches on one domain never meet; --ns NS
// chooses the namespace instead (containers started by hand on other hosts
// use run.namespace or their --ns, so a run spread over hosts meets there),
// and so does a secure run (its permissions name run.namespace's topics).
// A per_pipeline process group is started once per pipeline (--pipelines J,
// else run.pipelines), as <name>_p<j> with --pipeline j.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "launch_file.hpp"
#include "mosaic/bridge/node.hpp"
#include "run_options.hpp"

extern char** environ;
using namespace mosaic;

namespace {

std::atomic<int> g_signal{0};
void on_signal(int s) { g_signal = s; }

struct Child {
  std::string name;
  pid_t pid = -1;
  int fd = -1;
  std::string pending;
  bool running = true;
  int status = 0;
  bool restart_on_failure = false;
  bool rejoin = false;  // restart: rejoin
  size_t start = 0;     // which Start (main) it is
  // restart: rejoin: restarts so far, and when the pending one is due (none: 0).
  int rejoins = 0;
  std::chrono::steady_clock::time_point rejoin_at{};
};

std::string exe_dir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  return std::filesystem::path(buf).parent_path().string();
}

void flush_lines(Child& c, bool all) {
  size_t pos;
  while ((pos = c.pending.find('\n')) != std::string::npos) {
    std::printf("[%s] %s\n", c.name.c_str(), c.pending.substr(0, pos).c_str());
    c.pending.erase(0, pos + 1);
  }
  if (all && !c.pending.empty()) {
    std::printf("[%s] %s\n", c.name.c_str(), c.pending.c_str());
    c.pending.clear();
  }
  std::fflush(stdout);
}

void stop_all(std::vector<Child>& children, int sig) {
  for (auto& c : children)
    if (c.running) ::kill(c.pid, sig);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  for (auto& c : children) {
    while (c.running && std::chrono::steady_clock::now() < end) {
      int st;
      if (::waitpid(c.pid, &st, WNOHANG) == c.pid) {
        c.running = false;
        c.status = st;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    if (c.running) {
      ::kill(c.pid, SIGKILL);
      ::waitpid(c.pid, &c.status, 0);
      c.running = false;
    }
  }
}

/// How one start of the run ended.
struct Outcome {
  int exit_code = 0;
  std::string failed;        // the first process that failed ("" if none)
  bool restartable = false;  // it has restart: on-failure
};

/// A failed `restart: rejoin` process: the launcher's decision (main).
/// Returns true when it will be started again (at c.rejoin_at), so the run goes on.
using RejoinPolicy = std::function<bool(Child& c, const std::string& how)>;
/// Starts c again with --rejoin (main); false when it cannot be started.
using Respawn = std::function<bool(Child& c)>;

/// Prefixes and prints the children's output until every one has ended;
/// stops the others a grace second after the first failure, or on a signal.
/// A failed process that `rejoin` takes is started again by `respawn` when
/// its back-off is over, and the others go on meanwhile.
Outcome supervise(std::vector<Child>& children, const RejoinPolicy& rejoin, const Respawn& respawn) {
  Outcome o;
  std::chrono::steady_clock::time_point grace_until{};
  const auto drain = [](Child& c) {
    if (c.fd < 0) return;
    char buf[4096];
    ssize_t n;
    while ((n = ::read(c.fd, buf, sizeof buf)) > 0) c.pending.append(buf, static_cast<size_t>(n));
    flush_lines(c, true);
    ::close(c.fd);
    c.fd = -1;
  };
  for (;;) {
    std::vector<pollfd> fds;
    for (auto& c : children)
      if (c.fd >= 0) fds.push_back({c.fd, POLLIN, 0});
    if (!fds.empty()) ::poll(fds.data(), fds.size(), 50);
    else std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (auto& c : children) {
      if (c.fd < 0) continue;
      char buf[4096];
      ssize_t n;
      while ((n = ::read(c.fd, buf, sizeof buf)) > 0) c.pending.append(buf, static_cast<size_t>(n));
      flush_lines(c, false);
      if (n == 0) {
        ::close(c.fd);
        c.fd = -1;
        flush_lines(c, true);
      }
    }
    bool any_running = false;
    for (auto& c : children) {
      if (c.rejoin_at != std::chrono::steady_clock::time_point{}) {  // a rejoin waits for its back-off
        if (o.failed.empty() && !g_signal && std::chrono::steady_clock::now() >= c.rejoin_at) {
          c.rejoin_at = {};
          if (!respawn(c) && o.failed.empty()) {
            o.failed = c.name;
            o.exit_code = 1;
          }
        }
        any_running = any_running || c.running || c.rejoin_at != std::chrono::steady_clock::time_point{};
        continue;
      }
      if (!c.running) continue;
      int st;
      if (::waitpid(c.pid, &st, WNOHANG) == c.pid) {
        c.running = false;
        c.status = st;
        const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        if (code != 0 && o.failed.empty()) {
          const std::string how = std::string(WIFEXITED(st) ? "exited with status " : "was killed by signal ") +
                                  std::to_string(WIFEXITED(st) ? code : WTERMSIG(st));
          drain(c);  // its last words first
          // Status 2 is bad input (a launch file or option the container
          // refused): it would fail the same way again.
          if (!g_signal && !(WIFEXITED(st) && code == 2) && rejoin(c, how)) {
            any_running = true;
            continue;
          }
          std::fprintf(stderr, "mosaic launch: process '%s' %s; stopping the run\n", c.name.c_str(), how.c_str());
          o.failed = c.name;
          o.restartable = c.restart_on_failure;
          o.exit_code = 1;
        }
      }
      any_running = any_running || c.running;
    }
    if (!o.failed.empty() && any_running) {
      // A grace second first, so the survivors can report what they saw
      // (the plant's deadline misses), then stop them.
      if (grace_until == std::chrono::steady_clock::time_point{}) grace_until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
      if (std::chrono::steady_clock::now() >= grace_until) {
        stop_all(children, SIGTERM);
        any_running = false;
      }
    }
    if (g_signal && any_running) {
      stop_all(children, g_signal);
      o.exit_code = 128 + g_signal;
      o.restartable = false;
      any_running = false;
    }
    if (!any_running) break;
  }
  for (auto& c : children) drain(c);
  return o;
}

}  // namespace


int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help") {
    std::cout << "usage: mosaic launch FILE.yaml [--dds fastdds|cyclonedds] [--seeds N] [--quick] [--out DIR]\n"
                 "                            [--first-seed N] [--domain D] [--ns NS] [--ready-timeout S]\n"
                 "                            [--algorithm A] [--tau T] [--config FILE] [--pipelines J]\n"
                 "                            [--executor single|multi] [--threads N] [--security DIR]\n"
                 "                            [--checkpoint-every N] [--resume DIR] [--observers N]\n"
                 "                            [--learner-step fused|learners|messages]\n"
                 "--resume DIR continues a run whose --out was DIR (killed, or stopped) from the last\n"
                 "block that every component checkpointed; give the options it was started with.\n"
                 "Each launch gets a namespace of its own (<run.namespace>_<hex>, printed at the start);\n"
                 "--ns NS chooses it (needed to meet containers started by hand on other hosts).\n"
                 "A per_pipeline process runs once per pipeline (--pipelines J, else run.pipelines).\n"
                 "--security DIR (or run.security): DDS Security, each process as the identity of its name\n"
                 "(credentials: launch_scripts/mosaic security make DIR).\n"
                 "--observers N: step 0 waits until N readers outside the run (a live monitor, an rclpy\n"
                 "recorder) have matched the trial summaries, so they see every trial of a short run.\n";
    return argc < 2 ? 2 : 0;
  }
  const std::string file = argv[1];
  std::vector<std::string> pass;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    // Passed to every container as they are (mosaic_container checks them).
    const bool takes_value = run_option_takes_value(a);
    if (!takes_value && a != "--quick") {
      std::cerr << "mosaic launch: unknown option '" << a << "'\n";
      return 2;
    }
    if (a == "--identity") {
      std::cerr << "mosaic launch: --identity: each process runs as the identity of its name; give --identity to mosaic_container\n";
      return 2;
    }
    if (a == "--pipeline") {
      std::cerr << "mosaic launch: --pipeline: the launcher starts one container per pipeline of a per_pipeline process; "
                   "give --pipeline to mosaic_container\n";
      return 2;
    }
    pass.push_back(a);
    if (takes_value) {
      if (i + 1 >= argc) {
        std::cerr << "mosaic launch: " << a << " needs a value\n";
        return 2;
      }
      pass.push_back(argv[++i]);
      // Checked here too, so a bad value is refused once, before any container starts.
      if (const std::string problem = check_run_option(a, pass.back()); !problem.empty()) {
        std::cerr << "mosaic launch: " << problem << '\n';
        return 2;
      }
    }
  }
  LaunchFile lf;
  try {
    lf = load_launch_file(file);
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 2;
  }
  // DDS Security across vendors: Cyclone DDS 0.10 fails to answer Fast DDS
  // 2.9's authentication handshake ("Begin handshake reply failed: Failed to
  // convert octet sequence to ASN1 integer"; cyclonedds#701, #1547,
  // Fast-DDS#3259), with EC and RSA identities alike. Which pairs of
  // participants meet it depends on their GUIDs: measured here, the shipped
  // mixed-vendor file (plant on Fast DDS) authenticated in 8 of 8 runs, the
  // same layout with the vendors swapped in 0 of 8, and a stalled run waits
  // for its ready timeout. So a secure run is refused unless every process
  // uses one vendor (README "DDS Security").
  {
    std::string security = lf.security, dds_flag;
    for (size_t i = 0; i + 1 < pass.size(); ++i) {
      if (pass[i] == "--security") security = pass[i + 1];
      if (pass[i] == "--dds") dds_flag = pass[i + 1];
    }
    if (!security.empty() && dds_flag.empty()) {
      std::string first, other;
      for (const auto& p : lf.processes) {
        std::string v = p.dds.empty() ? lf.dds : p.dds;
        try {
          v = bridge::select_vendor(v);
        } catch (const std::exception& e) {
          std::cerr << "mosaic launch: " << e.what() << '\n';
          return 2;
        }
        if (first.empty()) first = p.name + " on " + v;
        else if (first.substr(first.rfind(' ') + 1) != v && other.empty()) other = p.name + " on " + v;
      }
      if (!other.empty()) {
        std::cerr << "mosaic launch: --security with mixed vendors (" << first << ", " << other
                  << ") is refused: Cyclone DDS 0.10 cannot answer Fast DDS 2.9's authentication handshake "
                     "(cyclonedds#1547, Fast-DDS#3259); give --dds to run every process on one vendor\n";
        return 2;
      }
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::string container = exe_dir() + "/mosaic_container";
  // The containers end when this process does, even by kill -9 (container_main: PR_SET_PDEATHSIG).
  ::setenv("MOSAIC_LAUNCHER_PID", std::to_string(::getpid()).c_str(), 1);
  // This launch's own run id, in every message (container_main: MOSAIC_RUN_ID),
  // and, unless --ns or DDS Security says otherwise, its own namespace.
  {
    std::random_device rd;
    char hex[17];
    std::snprintf(hex, sizeof hex, "%08x%08x", rd(), rd());
    ::setenv("MOSAIC_RUN_ID", (lf.ns + "-" + hex).c_str(), 1);
    bool ns_given = false, secure = !lf.security.empty();
    for (size_t i = 0; i + 1 < pass.size(); ++i) {
      ns_given = ns_given || pass[i] == "--ns";
      secure = secure || pass[i] == "--security";
    }
    std::string ns = lf.ns;
    if (!ns_given && !secure) {
      ns = lf.ns + "_" + hex;
      pass.push_back("--ns");
      pass.push_back(ns);
    }
    for (size_t i = 0; i + 1 < pass.size(); ++i)
      if (pass[i] == "--ns") ns = pass[i + 1];
    std::fprintf(stderr, "mosaic launch: namespace '%s'%s\n", ns.c_str(),
                 ns_given ? "" : secure ? " (the launch file's: DDS Security's permissions name it)" : " (this launch's own; --ns chooses one)");
  }
  // The pipelines a per_pipeline process group is started for.
  int pipelines = lf.pipelines;
  for (size_t i = 0; i + 1 < pass.size(); ++i)
    if (pass[i] == "--pipelines") pipelines = std::stoi(pass[i + 1]);
  struct Start {
    const LaunchProcess* process;
    std::string name;
    int pipeline;  // -1: the whole group in one container
  };
  std::vector<Start> starts;
  for (const auto& p : lf.processes) {
    if (!p.per_pipeline) starts.push_back({&p, p.name, -1});
    else
      for (int j = 0; j < pipelines; ++j) starts.push_back({&p, pipeline_process_name(p.name, j), j});
  }
  // --out: where the run's checkpoints are, for a restart (restart: on-failure).
  std::string out_dir;
  for (size_t i = 0; i + 1 < pass.size(); ++i)
    if (pass[i] == "--out") out_dir = pass[i + 1];
  int restarts = 0;
  // Starts the container of starts[i] (with --rejoin: the run is going on) into c; false when it cannot.
  const auto spawn = [&](size_t i, bool rejoin, Child& c) {
    const Start& st = starts[i];
    const LaunchProcess& p = *st.process;
    int pipefd[2];
    if (::pipe(pipefd) != 0) return false;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, pipefd[1], 1);
    posix_spawn_file_actions_adddup2(&fa, pipefd[1], 2);
    posix_spawn_file_actions_addclose(&fa, pipefd[0]);
    std::vector<std::string> args = {container, "--launch", file, "--process", p.name};
    if (st.pipeline >= 0) {
      args.push_back("--pipeline");
      args.push_back(std::to_string(st.pipeline));
    }
    for (size_t k = 0; k < pass.size(); ++k) {
      if (rejoin && pass[k] == "--resume") {  // a rejoin joins the run where it is, not at the cut (after a whole-run restart)
        ++k;
        continue;
      }
      args.push_back(pass[k]);
    }
    if (rejoin) args.push_back("--rejoin");
    std::vector<char*> argvv;
    for (auto& a : args) argvv.push_back(a.data());
    argvv.push_back(nullptr);
    c.name = st.name;
    c.start = i;
    c.restart_on_failure = p.restart_on_failure;
    c.rejoin = p.rejoin;
    const bool ok = posix_spawn(&c.pid, container.c_str(), &fa, nullptr, argvv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&fa);
    ::close(pipefd[1]);
    if (!ok) {
      ::close(pipefd[0]);
      std::cerr << "mosaic launch: cannot start " << container << " for process '" << st.name << "'\n";
      return false;
    }
    c.fd = pipefd[0];
    c.running = true;
    c.pending.clear();
    ::fcntl(c.fd, F_SETFL, O_NONBLOCK);
    return true;
  };
  // restart: rejoin. Only the failed process starts again: its learners
  // reload their own checkpoints and replay their input journals (needs
  // --out), while the plant holds its State and the others wait.
  const RejoinPolicy rejoin = [&](Child& c, const std::string& how) {
    if (!c.rejoin) return false;
    if (out_dir.empty()) {
      std::fprintf(stderr, "mosaic launch: process '%s' %s; it has restart: rejoin, but without --out it has no checkpoints and journal to rejoin from\n",
                   c.name.c_str(), how.c_str());
      return false;
    }
    if (c.rejoins == lf.restart_limit) {
      std::fprintf(stderr, "mosaic launch: process '%s' %s; %d restart(s) of at most %d (run.restart_limit) used\n", c.name.c_str(), how.c_str(),
                   c.rejoins, lf.restart_limit);
      return false;
    }
    ++c.rejoins;
    const int wait = 1 << std::min(c.rejoins - 1, 5);  // back-off: 1, 2, 4 ... 32 s
    std::fprintf(stderr, "mosaic launch: process '%s' %s; restarting it alone in %d s to rejoin the run (restart %d of at most %d)\n",
                 c.name.c_str(), how.c_str(), wait, c.rejoins, lf.restart_limit);
    std::fflush(stderr);
    c.rejoin_at = std::chrono::steady_clock::now() + std::chrono::seconds(wait);
    return true;
  };
  const Respawn respawn = [&](Child& c) { return spawn(c.start, true, c); };  // c.rejoins stays
  for (;;) {
    std::vector<Child> children;
    for (size_t i = 0; i < starts.size(); ++i) {
      Child c;
      if (!spawn(i, false, c)) {
        stop_all(children, SIGTERM);
        return 1;
      }
      children.push_back(std::move(c));
    }
    const Outcome o = supervise(children, rejoin, respawn);
    if (o.exit_code == 0 || !o.restartable || g_signal) return o.exit_code;
    // restart: on-failure. The lock-step is one consistent cut, so the whole
    // run goes back to the last block every component checkpointed (a single
    // learner restarted alone would rejoin a run that has moved on, and the
    // numbers would no longer be those of an uninterrupted run).
    if (out_dir.empty()) {
      std::fprintf(stderr, "mosaic launch: process '%s' has restart: on-failure, but without --out the run has no checkpoints to restart from\n",
                   o.failed.c_str());
      return o.exit_code;
    }
    if (restarts == lf.restart_limit) {
      std::fprintf(stderr, "mosaic launch: process '%s' failed again; %d restart(s) of at most %d (run.restart_limit) used, ending the run\n",
                   o.failed.c_str(), restarts, lf.restart_limit);
      return o.exit_code;
    }
    ++restarts;
    const int wait = 1 << std::min(restarts - 1, 5);  // back-off: 1, 2, 4 ... 32 s
    std::fprintf(stderr, "mosaic launch: restarting the run in %d s from its last checkpoint in %s (restart %d of at most %d)\n", wait,
                 out_dir.c_str(), restarts, lf.restart_limit);
    std::fflush(stderr);
    for (int t = 0; t < wait * 10 && !g_signal; ++t) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (g_signal) return 128 + g_signal;
    if (std::find(pass.begin(), pass.end(), "--resume") == pass.end()) {
      pass.push_back("--resume");
      pass.push_back(out_dir);
    }
  }
}
