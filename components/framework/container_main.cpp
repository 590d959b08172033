// mosaic_container: hosts plug-in components in one process (the analogue of
// rclcpp_components' component_container).
//
//   mosaic_container --launch FILE --process NAME [options]
//   mosaic_container --component PLUGIN[=NAME] ... --params FILE [options]
// options: --dds fastdds|cyclonedds, --ns NS, --domain D, --quick, --seeds N,
//          --first-seed N, --out DIR, --ready-timeout S, --executor single,
//          --pipelines J [--pipeline j[-k]] (of a per_pipeline process: only these),
//          --security DIR [--identity NAME] (DDS Security; NAME defaults to the
//          process name, or the only component's name), --rejoin (see below)
// --rejoin: this process's learners join a run that is going on, each from its
// own latest checkpoint and input journal in OUT/checkpoints (the process
// has restart: rejoin; framework/journal.hpp); mosaic_launch restarts a
// failed `restart: rejoin` process this way, and by hand on another host it
// is the same command line with --rejoin added. No start barrier: the run has started.
// Exit status: 0 when every component finished, 1 when one failed (named on
// stderr), 2 for bad input (unknown plug-in, missing library, duplicate
// name, bad parameter), 130/143 after SIGINT/SIGTERM (stopped within 2 s).
#include <dlfcn.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <type_traits>
#include <atomic>
#include <mutex>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <thread>

#include "checkpoints.hpp"
#include "component.hpp"
#include "fused_step.hpp"
#include "launch_file.hpp"
#include "parameters.hpp"
#include "run_options.hpp"
#include "plugin_manifest.hpp"
#include "start_barrier.hpp"
#include "mosaic/bridge/security.hpp"

using namespace mosaic;
namespace fs = std::filesystem;

namespace {

std::atomic<int> g_signal{0};
/// Until the components are configured (pretraining can take seconds) a
/// signal ends the process at once: nothing has been written yet. Afterwards
/// the main loop stops the run and the vendors' participants cleanly.
std::atomic<bool> g_configured{false};
void on_signal(int s) {
  g_signal = s;
  if (!g_configured) ::_exit(128 + s);
}

[[noreturn]] void fail(int code, const std::string& msg) {
  std::cerr << "mosaic_container: " << msg << '\n';
  std::exit(code);
}

/// A whole-string number for `option`, or exit 2 naming the option and the text.
template <class T>
T number_arg(const std::string& option, const std::string& text) {
  try {
    size_t used = 0;
    const T v = std::is_integral_v<T> ? static_cast<T>(std::stoi(text, &used)) : static_cast<T>(std::stod(text, &used));
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  fail(2, option + ": expected " + (std::is_integral_v<T> ? "an integer" : "a number") + ", got '" + text + "'");
}
int int_arg(const std::string& option, const std::string& text) { return number_arg<int>(option, text); }
double double_arg(const std::string& option, const std::string& text) { return number_arg<double>(option, text); }

/// Two runs in one namespace and domain break each other (issue 14): "" or
/// why this one must not start, naming the other.
std::string other_run(const StartBarrier& barrier, const std::string& ns, int domain) {
  const std::string c = barrier.conflict();
  return c.empty() ? c
                   : "another run is using namespace '" + ns + "' on domain " + std::to_string(domain) + ": " + c +
                         "; give each run its own --ns or --domain";
}

struct Spec {
  std::string plugin, name;
  YAML::Node parameters;
  bridge::QosOverrides qos_overrides;
};

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // Started by mosaic_launch (which sets MOSAIC_LAUNCHER_PID): end with it, so
  // a launcher killed with -9 leaves no container running unsupervised. A
  // container started by hand on another host does not have the variable.
  if (const char* launcher = std::getenv("MOSAIC_LAUNCHER_PID")) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (std::to_string(::getppid()) != launcher) fail(1, "its launcher (pid " + std::string(launcher) + ") has already ended");
  }
  std::string launch, process, dds, ns, params_file, qos_file, out, executor = "single", config, algorithm;
  std::string security, identity;  // DDS Security credentials folder and this participant's identity
  double tau = 0.0;
  int domain = -1, seeds = 0, first_seed = -1, threads = 0, pipelines = 0;  // pipelines 0: the launch file's (1)
  std::string hosted_arg;  // --pipeline j[-k]: the pipelines this container runs of a per_pipeline process
  double ready_timeout = 60.0;
  // [s] how long a component's required peers (the matched readers and
  // writers it waited for at the start) may stay missing during the run before
  // this container ends: the process that hosted them has left or is cut off.
  // Under mosaic_launch the launcher ends the run first; a container started
  // by hand on another host would otherwise wait for the next State forever.
  // The default is the plant's own bound (deadline_misses_to_fail 12 x
  // action_deadline 5 s), well above both vendors' 10 s lease.
  double peer_timeout = 60.0;
  bool quick = false;
  std::string resume;         // --resume DIR: the run's --out, continued from its checkpoints
  int checkpoint_every = -1;  // blocks (0: no checkpoints; -1: the launch file's, else 10: see README)
  int observers = 0;          // readers outside the run the plants wait for (RunParameters::observers)
  bool rejoin = false;        // --rejoin: join the run that is going on (RunParameters::rejoin)
  bool journal = false;       // the process has restart: rejoin: its learners journal their inputs
  std::string learner_step = "fused";  // --learner-step: fuse a pipeline's learners (and plant) when they are all here (fused_step.hpp)
  std::vector<std::string> component_args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) fail(2, a + " needs a value");
      const std::string v = argv[++i];
      if (const std::string problem = check_run_option(a, v); !problem.empty()) fail(2, problem);
      return v;
    };
    if (a == "--launch") launch = next();
    else if (a == "--process") process = next();
    else if (a == "--dds") dds = next();
    else if (a == "--ns") ns = next();
    else if (a == "--domain") domain = int_arg(a, next());
    else if (a == "--component") component_args.push_back(next());
    else if (a == "--params") params_file = next();
    else if (a == "--qos") qos_file = next();
    else if (a == "--quick") quick = true;
    else if (a == "--rejoin") rejoin = true;
    else if (a == "--seeds") seeds = int_arg(a, next());
    else if (a == "--first-seed") first_seed = int_arg(a, next());
    else if (a == "--out") out = next();
    else if (a == "--ready-timeout") ready_timeout = double_arg(a, next());
    else if (a == "--peer-timeout") peer_timeout = double_arg(a, next());
    else if (a == "--executor") executor = next();
    else if (a == "--learner-step") learner_step = next();
    else if (a == "--threads") threads = int_arg(a, next());
    else if (a == "--pipelines") pipelines = int_arg(a, next());
    else if (a == "--pipeline") hosted_arg = next();
    else if (a == "--config") config = next();
    else if (a == "--algorithm") algorithm = next();
    else if (a == "--security") security = next();
    else if (a == "--identity") identity = next();
    else if (a == "--resume") resume = next();
    else if (a == "--checkpoint-every") checkpoint_every = int_arg(a, next());
    else if (a == "--observers") observers = int_arg(a, next());
    else if (a == "--tau") {
      tau = double_arg(a, next());
      if (!(tau > 0.0)) fail(2, "--tau: must be > 0 [s]");
    }
    else if (a == "-h" || a == "--help") {
      std::cout << "usage: mosaic_container (--launch FILE --process NAME | --component PLUGIN[=NAME]... [--params FILE] [--qos FILE])\n"
                   "       [--dds fastdds|cyclonedds] [--ns NS] [--domain D] [--quick] [--seeds N] [--first-seed N]\n"
                   "       [--out DIR] [--config FILE] [--algorithm mosaic-mr|flat|mmrl] [--tau T]\n"
                   "       [--ready-timeout S] [--peer-timeout S] [--executor single|multi] [--threads N] [--security DIR [--identity NAME]]\n"
                   "       [--checkpoint-every N] [--resume DIR] [--observers N] [--rejoin] [--learner-step fused|learners|messages]\n"
                   "  --peer-timeout S: end (status 1, naming the topics) when a component's peers stay\n"
                   "  unmatched for S seconds during the run (default 60)\n"
                   "  --checkpoint-every N: each component writes its part of the run's state every N\n"
                   "  blocks into OUT/checkpoints (default 10 when --out is given; 0: none)\n"
                   "  --resume DIR: continue the run whose --out was DIR from the last block every\n"
                   "  component of the launch file checkpointed (same options as the first start)\n"
                   "  --rejoin: join the run that is going on: each component from its own latest checkpoint\n"
                   "  and input journal in OUT/checkpoints (a process with restart: rejoin, restarted)\n"
                   "  --observers N: the plant starts step 0 only when N readers outside the run (a live\n"
                   "  monitor, an rclpy recorder) have matched its trial summaries, so they get every trial\n"
                   "  --executor multi: N worker threads (default: the cores) run the components'\n"
                   "  callbacks, each component's one at a time (single: all on the main thread)\n"
                   "  --pipelines J: J copies of the run (the recorder once), each on its share of\n"
                   "  the seeds, in <ns>/p0 .. <ns>/p<J-1>; with --executor multi they run in parallel\n"
                   "  --learner-step fused (default): where this process hosts a pipeline's reward, forward,\n"
                   "  rl and arbiter components, they pass each step's numbers to each other in one call and\n"
                   "  publish only what a reader wants (the same numbers), and a plant that can (the pendulum's)\n"
                   "  drives that call; learners: the four fused, the plant on messages; messages: every\n"
                   "  stage on its topics\n"
                   "  --pipeline j (or j-k): of a per_pipeline process (launch file), run only pipeline j\n"
                   "  (j to k) of the J; start one container per share, on one host or several\n"
                   "  --security DIR: authentication, access control and encryption (DDS Security) with the\n"
                   "  credentials of DIR/<identity> (launch_scripts/mosaic security make DIR); the identity\n"
                   "  is the process name unless --identity names another\n";
      return 0;
    } else fail(2, "unknown option '" + a + "'");
  }
  if (executor != "single" && executor != "multi") fail(2, "--executor: expected single or multi, got '" + executor + "'");
  if (threads < 1) threads = executor == "multi" ? std::max(2u, std::thread::hardware_concurrency()) : 1;
  if (executor == "single" && threads != 1) fail(2, "--threads needs --executor multi");
  if (pipelines < 0) fail(2, "--pipelines: expected 1 or more, got " + std::to_string(pipelines));
  bool per_pipeline = false;  // the launch file's process runs pipeline by pipeline (launch_file.hpp)

  std::vector<Spec> specs;
  bridge::TransportConfig transport;
  std::string source;
  bool intra_process = true;
  std::vector<std::string> launch_processes;  // every process of the launch file, for the start barrier
  try {
    if (!launch.empty()) {
      const LaunchFile lf = load_launch_file(launch);
      const LaunchProcess* p = lf.find(process);
      if (!p) fail(2, launch + ": no process named '" + process + "'");
      if (dds.empty()) dds = p->dds.empty() ? lf.dds : p->dds;
      if (ns.empty()) ns = lf.ns;
      if (domain < 0) domain = lf.domain_id;
      transport = lf.transport;
      intra_process = lf.intra_process;
      source = launch;
      install_qos_profiles(lf.qos);
      if (algorithm.empty()) algorithm = lf.algorithm;
      if (tau <= 0.0) tau = lf.tau;
      if (security.empty()) security = lf.security;
      if (identity.empty()) identity = process;
      if (checkpoint_every < 0) checkpoint_every = lf.checkpoint_every;
      if (pipelines == 0) pipelines = lf.pipelines;
      per_pipeline = p->per_pipeline;
      journal = p->rejoin;
      if (const std::string problem = keep_local_interfaces(transport); !problem.empty()) fail(2, launch + ": " + problem);
      // Started by mosaic_launch: the launch's own run id (MOSAIC_RUN_ID,
      // "<ns>-<random hex>") replaces the launch file's default one (the
      // namespace), so every message of another run, even one in the same
      // namespace, is dropped and counted. A run_id set in the file stays.
      const char* run_id = std::getenv("MOSAIC_RUN_ID");
      for (const auto& c : p->components) {
        specs.push_back({c.plugin, c.name, c.parameters, c.qos_overrides});
        move_overrides_namespace(specs.back().qos_overrides, lf.ns, ns);
        if (run_id && specs.back().parameters["run_id"].as<std::string>("") == lf.ns) {
          specs.back().parameters = YAML::Clone(c.parameters);
          specs.back().parameters["run_id"] = run_id;
        }
      }
      launch_processes = barrier_names(lf, pipelines);
    } else {
      YAML::Node params;
      if (!params_file.empty()) params = load_yaml_file(params_file);
      source = params_file.empty() ? "(command line)" : params_file;
      bridge::QosOverrides all;
      if (!qos_file.empty()) {
        const QosFile qf = load_qos_file(qos_file);
        install_qos_profiles(qf);
        all = qf.overrides;
      }
      // ROS 2 parameter file shape: <name>: {ros__parameters: {...}}, and
      // /** for every node (only its qos_overrides are used here).
      if (params && params["/**"] && params["/**"]["ros__parameters"]) {
        YAML::Node every = YAML::Clone(params["/**"]["ros__parameters"]);
        all = take_qos_overrides(every, all, params_file);
      }
      for (const auto& c : component_args) {
        const auto eq = c.find('=');
        Spec s{c.substr(0, eq), eq == std::string::npos ? c : c.substr(eq + 1), YAML::Node(YAML::NodeType::Map), all};
        if (params && params[s.name] && params[s.name]["ros__parameters"]) s.parameters = YAML::Clone(params[s.name]["ros__parameters"]);
        s.qos_overrides = take_qos_overrides(s.parameters, all, params_file);
        specs.push_back(s);
      }
    }
  } catch (const std::exception& e) {
    fail(2, e.what());
  }
  if (specs.empty()) fail(2, "no components to run (give --launch and --process, or --component)");
  if (pipelines == 0) pipelines = 1;
  // The pipelines this container runs: all, or of a per_pipeline process the --pipeline share.
  int hosted_first = 0, hosted_last = pipelines - 1;
  if (!hosted_arg.empty()) {
    if (!per_pipeline) fail(2, "--pipeline " + hosted_arg + ": process '" + process + "' is not per_pipeline in " + launch);
    if (!parse_pipeline_share(hosted_arg, hosted_first, hosted_last) || hosted_last >= pipelines)
      fail(2, "--pipeline: expected j or j-k within 0.." + std::to_string(pipelines - 1) + " (--pipelines " + std::to_string(pipelines) +
                  "), got '" + hosted_arg + "'");
  }
  // This container's names at the start barrier.
  std::vector<std::string> barrier_own = {process};
  if (per_pipeline) {
    barrier_own.clear();
    for (int j = hosted_first; j <= hosted_last; ++j) barrier_own.push_back(pipeline_process_name(process, j));
  }
  // Checkpoints go to OUT/checkpoints; a resume finds, per pipeline, the last
  // block every component of the run (every process of the launch file) has.
  if (!resume.empty()) {
    if (!out.empty() && std::filesystem::path(out) != std::filesystem::path(resume))
      fail(2, "--resume " + resume + " continues the run whose --out was that folder; drop --out or give the same folder");
    out = resume;
  }
  // restart: rejoin (framework/journal.hpp): a rejoin is this process's
  // restart alone, into the run where it is, from what OUT/checkpoints holds.
  journal = journal || rejoin;
  if (rejoin && !resume.empty()) fail(2, "--rejoin joins the run that is going on; --resume starts the whole run again: give one");
  if (rejoin && out.empty()) fail(2, "--rejoin needs --out, the run's folder (its checkpoints and input journals are there)");
  if (journal && executor != "single")
    fail(2, "restart: rejoin needs --executor single (a rejoin replays the journal while the components are configured, "
            "before any callback of theirs may run)");
  if (checkpoint_every < 0) checkpoint_every = 10;
  std::string checkpoint_dir, cuts;
  if (!out.empty() && checkpoint_every > 0) checkpoint_dir = (std::filesystem::path(out) / "checkpoints").string();
  if (rejoin && checkpoint_dir.empty()) fail(2, "--rejoin needs checkpoints (--checkpoint-every 0 turns them off)");
  if (!resume.empty()) {
    checkpoint_dir = (std::filesystem::path(out) / "checkpoints").string();
    std::vector<std::string> run_components;
    if (!launch.empty()) {
      for (const auto& q : load_launch_file(launch).processes)
        for (const auto& c : q.components) run_components.push_back(c.name);
    } else {
      for (const auto& sp : specs) run_components.push_back(sp.name);
    }
    const std::vector<ResumeCut> found = resume_cuts(checkpoint_dir, run_components, pipelines);
    for (size_t j = 0; j < found.size(); ++j) {
      if (found[j].valid())
        std::fprintf(stderr, "%s: pipeline %zu resumes after seed %d, block %d (%s)\n", process.empty() ? "container" : process.c_str(),
                     j, found[j].seed, found[j].block, checkpoint_dir.c_str());
      else
        std::fprintf(stderr, "%s: pipeline %zu has no block that every component checkpointed in %s: it starts afresh\n",
                     process.empty() ? "container" : process.c_str(), j, checkpoint_dir.c_str());
    }
    cuts = format_cuts(found);
  }
  if (domain < 0) domain = 0;

  // Only the libraries of the plug-ins asked for are loaded (plugin_manifest.hpp).
  std::set<std::string> names;
  for (const auto& s : specs) {
    try {
      load_plugin(PluginKind::component, s.plugin);
    } catch (const std::exception& e) {
      fail(2, "component '" + s.name + "': " + e.what());
    }
    if (!component_registry().count(s.plugin))
      fail(2, "component '" + s.name + "': the library the manifest lists for plug-in '" + s.plugin +
                  "' does not register it (its mosaic_component() COMPONENTS list is wrong)");
    if (!names.insert(s.name).second) fail(2, "duplicate component name '" + s.name + "'");
  }

  std::shared_ptr<bridge::Backend> backend;
  try {
    bridge::TransportConfig tc = transport;
    tc.domain_id = domain;
    if (!security.empty()) {
      if (identity.empty() && specs.size() == 1) identity = specs.front().name;
      if (identity.empty()) fail(2, "--security: give --identity NAME (several components, no process name)");
      tc.security = bridge::security_files(security, identity);
    }
    backend = bridge::load_backend(bridge::select_vendor(dds), tc);
  } catch (const std::exception& e) {
    fail(2, e.what());
  }
  auto executor_ptr = std::make_shared<bridge::Executor>(threads);
  // A run of several processes starts only when every one of them is
  // matched: see start_barrier.hpp for the race this closes. Made before the
  // components (whose configure can pretrain for seconds) so its own
  // discovery is done by then.
  std::unique_ptr<StartBarrier> barrier;
  if (launch_processes.size() > 1 && !rejoin) barrier = std::make_unique<StartBarrier>(backend, ns, barrier_own, launch_processes, executor_ptr);
  std::vector<std::unique_ptr<Component>> components;
  std::vector<std::unique_ptr<bridge::Node>> nodes;
  std::vector<std::string> instance_names;
  // The fused step (fused_step.hpp): one per pipeline when this process hosts
  // each of the four learner stages once, delivers in-process, and does not
  // journal (a rejoin replays one component's inputs as messages).
  // Indexed by pipeline; the pipelines this process hosts (hosted_first..hosted_last) get one.
  // Each spec's first instance is made here, once: its stage decides, and a
  // plug-in's constructor (a robot's driver, say) runs only for instances the run uses.
  std::vector<std::unique_ptr<Component>> firsts;
  for (const auto& s : specs) firsts.push_back(component_registry().at(s.plugin)());
  std::vector<std::shared_ptr<FusedStep>> fused;
  // A plant that can drive the step (FusedPlant), once in the process, does with --learner-step fused.
  bool plant_drives = false;
  if (learner_step != "messages" && intra_process && !journal && !rejoin) {
    int stages[FusedStage::roles] = {}, plants = 0;
    for (const auto& c : firsts) {
      if (const auto* st = dynamic_cast<const FusedStage*>(c.get())) ++stages[st->role()];
      if (dynamic_cast<const FusedPlant*>(c.get())) ++plants;
    }
    if (std::all_of(std::begin(stages), std::end(stages), [](int n) { return n == 1; })) {
      plant_drives = learner_step == "fused" && plants == 1;
      fused.resize(static_cast<size_t>(pipelines));
      for (int j = hosted_first; j <= hosted_last; ++j) {
        fused[static_cast<size_t>(j)] = std::make_shared<FusedStep>();
        if (plant_drives) fused[static_cast<size_t>(j)]->drive_by_plant();
      }
    }
  }
  const size_t fused_steps = static_cast<size_t>(std::count_if(fused.begin(), fused.end(), [](const auto& f) { return f != nullptr; }));
  for (size_t i = 0; i < specs.size(); ++i) {
    const Spec& s = specs[i];
    // One instance, or with --pipelines J one per pipeline (name_p<j> in
    // <ns>/p<j>, on executor lane j) unless the component aggregates the run.
    std::unique_ptr<Component> first = std::move(firsts[i]);
    if (journal && !first->can_rejoin())
      fail(2, "component '" + s.name + "' (" + s.plugin + ") cannot rejoin a running run, so its process '" + process +
                  "' cannot have restart: rejoin (that is for learners; a plant holds the run's clock: give it restart: on-failure)");
    const bool replicate = pipelines > 1 && !first->aggregates_pipelines();
    if (per_pipeline && pipelines > 1 && !replicate)
      fail(2, "component '" + s.name + "' gathers every pipeline; it cannot be in per_pipeline process '" + process +
                  "' (give it a process of its own)");
    for (int j = replicate ? hosted_first : 0; j <= (replicate ? hosted_last : 0); ++j) {
      const std::string name = replicate ? s.name + "_p" + std::to_string(j) : s.name;
      const std::string node_ns = replicate ? ns + "/p" + std::to_string(j) : ns;
      nodes.push_back(std::make_unique<bridge::Node>(backend, node_ns, name, executor_ptr, intra_process, replicate ? j - hosted_first : 0));
      nodes.back()->set_qos_overrides(s.qos_overrides);
      nodes.back()->on_qos_incompatible([name](const std::string& topic, const std::string& policy) {
        std::fprintf(stderr, "%s: incompatible QoS on %s: %s\n", name.c_str(), topic.c_str(), policy.c_str());
      });
      components.push_back(first ? std::move(first) : component_registry().at(s.plugin)());
      instance_names.push_back(name);
      // The run's options reach the plug-in as parameter overrides (parameters.hpp).
      RunParameters run;
      run.config = config;
      run.seeds = seeds;
      run.first_seed = first_seed;
      run.quick = quick;
      run.out_dir = out;
      run.algorithm = algorithm;
      run.tau = tau;
      run.pipelines = pipelines;
      run.pipeline = pipelines == 1 ? 0 : replicate ? j : -1;
      run.checkpoint_dir = checkpoint_dir;
      run.checkpoint_every = checkpoint_every;
      run.resume_cuts = cuts;
      run.observers = observers;
      run.journal = journal;  // ComponentCheckpoints::journaling: only with a checkpoint folder
      run.rejoin = rejoin;
      YAML::Node params = s.parameters ? YAML::Clone(s.parameters) : YAML::Node(YAML::NodeType::Map);
      for (const auto& kv : run_parameter_overrides(run, !config.empty(), !out.empty()))
        params[kv.first.as<std::string>()] = kv.second;
      ComponentContext ctx{name, params, source, nullptr};
      if (!fused.empty() && (dynamic_cast<const FusedStage*>(components.back().get()) ||
                             (plant_drives && dynamic_cast<const FusedPlant*>(components.back().get()))))
        ctx.fused = fused[static_cast<size_t>(j)];
      try {
        components.back()->configure(*nodes.back(), ctx);
      } catch (const std::exception& e) {
        fail(2, "component '" + name + "': " + e.what());
      }
    }
  }
  for (const auto& f : fused)
    if (f && !f->complete()) fail(2, "a pipeline's fused learner step lacks one of its four components (--learner-step messages runs them apart)");
  g_configured = true;
  if (g_signal) return 128 + g_signal;
  // Refusing to start: leave the domain in order (the vendors tell the other
  // run's writers that this process's readers are gone; a reader that just
  // vanished would hold their unacknowledged samples until its lease ends).
  const auto refuse = [&](const std::string& why) {
    std::cerr << "mosaic_container: " << why << '\n';
    executor_ptr->shutdown();
    components.clear();
    nodes.clear();
    barrier.reset();
    backend.reset();
    return 1;
  };
  // Lock-step start: every expected reader matched, or a named error.
  const auto ready_by = std::chrono::steady_clock::now() + std::chrono::duration<double>(ready_timeout);
  for (;;) {
    std::string missing;
    for (size_t i = 0; i < components.size(); ++i)
      for (const auto& m : components[i]->missing_readers()) missing += (missing.empty() ? "" : ", ") + instance_names[i] + ": " + m;
    if (missing.empty()) break;
    if (g_signal) return 128 + g_signal;
    if (barrier)
      if (const std::string why = other_run(*barrier, ns, domain); !why.empty()) return refuse(why);
    if (std::chrono::steady_clock::now() > ready_by)
      fail(1, "not every reader matched within " + std::to_string(static_cast<int>(ready_timeout)) + " s: " + missing);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (barrier) {
    barrier->announce();
    for (;;) {
      if (const std::string why = other_run(*barrier, ns, domain); !why.empty()) return refuse(why);
      const std::vector<std::string> waiting = barrier->missing();
      if (waiting.empty()) break;
      if (g_signal) return 128 + g_signal;
      if (std::chrono::steady_clock::now() > ready_by) {
        std::string names;
        for (const auto& w : waiting) names += (names.empty() ? "" : ", ") + w;
        fail(1, "not every process of " + launch + " was ready within " + std::to_string(static_cast<int>(ready_timeout)) +
                    " s: waiting for " + names);
      }
      executor_ptr->spin_some(std::chrono::milliseconds(10));  // delivers the barrier's samples
    }
  }
  std::fprintf(stderr, "mosaic_container: %zu component(s) ready on %s, namespace '%s', domain %d%s%s\n", components.size(),
               backend->vendor().c_str(), ns.c_str(), domain, security.empty() ? "" : (", DDS Security as '" + identity + "'").c_str(),
               fused_steps == 0 ? ""
                                : (", learners fused in " + std::to_string(fused_steps) + " step(s)" + (plant_drives ? " driven by the plant" : ""))
                                      .c_str());
  // A component is touched only on its node's strand: start, callbacks and
  // ticks never overlap, with one thread or many. Its state reaches this
  // thread through the flags below.
  struct Flags {
    std::atomic<bool> done{false}, failed{false}, tick_pending{false};
    std::mutex mutex;
    std::string status;
  };
  std::vector<std::unique_ptr<Flags>> flags;
  for (size_t i = 0; i < components.size(); ++i) {
    flags.push_back(std::make_unique<Flags>());
    Component* c = components[i].get();
    nodes[i]->post([c] { c->start(); });
  }
  const auto tick = [&](size_t i, std::chrono::steady_clock::time_point now) {
    Component* c = components[i].get();
    Flags* f = flags[i].get();
    if (f->tick_pending.exchange(true)) return;  // the last one has not run yet
    nodes[i]->post([c, f, now] {
      c->tick(now);
      if (c->exit_code() != 0 && !f->failed) {
        std::lock_guard<std::mutex> lock(f->mutex);
        f->status = c->status();
        f->failed = true;
      }
      f->done = c->done();
      f->tick_pending = false;
    });
  };
  int code = 0;
  auto last_tick = std::chrono::steady_clock::now();
  auto last_peer_check = last_tick;
  // Since when each component has missed a required peer (none: all matched).
  std::vector<std::optional<std::chrono::steady_clock::time_point>> peers_lost_since(components.size());
  for (;;) {
    executor_ptr->spin_some(std::chrono::milliseconds(10));
    const auto now = std::chrono::steady_clock::now();
    // Ticks (deadlines, the end of the run) at most every millisecond: a
    // spin returns after every batch of callbacks, thousands of times a second.
    if (now - last_tick < std::chrono::milliseconds(1) && !g_signal) continue;
    last_tick = now;
    bool all_done = true;
    for (size_t i = 0; i < components.size(); ++i) {
      if (const std::string threw = nodes[i]->failure(); !threw.empty()) {
        std::fprintf(stderr, "mosaic_container: component '%s' failed: a callback threw: %s\n", instance_names[i].c_str(), threw.c_str());
        code = 1;
        continue;
      }
      tick(i, now);
      if (flags[i]->failed) {
        std::lock_guard<std::mutex> lock(flags[i]->mutex);
        std::fprintf(stderr, "mosaic_container: component '%s' failed: %s\n", instance_names[i].c_str(), flags[i]->status.c_str());
        code = 1;
      }
      all_done = all_done && flags[i]->done;
    }
    if (now - last_peer_check >= std::chrono::seconds(1)) {  // matched counts: the vendors' listeners keep them
      last_peer_check = now;
      for (size_t i = 0; i < components.size(); ++i) {
        std::vector<std::string> missing = flags[i]->done ? std::vector<std::string>{} : components[i]->missing_readers();
        // A component that gathers every pipeline (the recorder) outlives the
        // pipelines that finished first: it has lost its peers only when all are gone.
        if (components[i]->aggregates_pipelines() && missing.size() < components[i]->required_peers()) missing.clear();
        if (missing.empty()) {
          peers_lost_since[i].reset();
        } else if (!peers_lost_since[i]) {
          peers_lost_since[i] = now;
        } else if (std::chrono::duration<double>(now - *peers_lost_since[i]).count() >= peer_timeout) {
          std::string names;
          for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
          std::fprintf(stderr,
                       "mosaic_container: component '%s' failed: its peers have been gone for %.0f s (%s): the process "
                       "that hosted them left the run or is cut off (--peer-timeout)\n",
                       instance_names[i].c_str(), peer_timeout, names.c_str());
          code = 1;
        }
      }
    }
    if (executor_ptr->threads() == 1) executor_ptr->spin_some(std::chrono::milliseconds(0));  // run the ticks just posted
    if (code || all_done) break;
    if (g_signal) {
      code = 128 + g_signal;
      break;
    }
  }
  executor_ptr->shutdown();  // no callback runs from here on
  backend->flush(code == 0 ? 10.0 : 0.5);  // let the last reliable samples reach their readers
  components.clear();
  nodes.clear();
  backend.reset();
  return code;
}
