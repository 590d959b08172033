// mosaic_dds_probe: publishes or receives known State and Responsibility
// samples through the bridge, to test a vendor pair end to end.
//   mosaic_dds_probe pub|sub|ping|pong|intrude|watch --dds VENDOR [--domain D] [--ns NS]
//                    [--count N] [--qos PROFILE] [--timeout S] [--security DIR --identity NAME]
//                    [--shared-memory] [--block] [--topic T]
// pub waits for a reader, sends N samples of each type and waits until the
// reader has acknowledged them (so reliable samples are not cut off); sub checks every
// field of every sample and exits 0 once it has all of them. Incompatible QoS
// is printed as "incompatible qos: TOPIC POLICY" and exits 3.
// ping/pong: a raw two-process round trip of a State sample (the size the
// plant sends) over the bridge; ping prints the median round trip, the floor
// of one lock-step hop (one way = half of it).
// intrude: a participant that is not part of the run (issue 14): for every
// State(k) it reads on rt/NS/state it publishes Action(k) with u = +10 [N m]
// on rt/NS/action, until --timeout; then prints what it saw and did. With
// --security DIR --identity NAME it joins with those credentials (e.g. the
// outsider identity: authenticated, no permission to publish); a refused
// Action writer is printed and it goes on reading. Exit 0 either way.
// watch: a reader outside a run of the Responsibility topic --topic T (e.g.
// reward/responsibility) with the lock-step QoS, until the run's writer has
// come and gone (or --timeout); prints how many samples it got, the first and
// last step and the breaks in the steps' sequence, as
// "watch: samples N steps A..B gaps G layer L modules M".
// --security DIR --identity NAME: DDS Security for any mode (security.hpp).
// --shared-memory: the loopback profile with Fast DDS's shared-memory
// transport (launch files' transport.shared_memory), so ping/pong measure the
// floor of a run that uses it.
// --block: ping waits for each answer in the executor's blocking wait, as a
// component does, instead of polling it (the default): both ends then wake
// for every sample, the way every hop of a lock-step run does.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "mosaic/bridge/node.hpp"
#include "mosaic/bridge/security.hpp"
#include "mosaic/msg/all.hpp"

using namespace mosaic;
using namespace std::chrono_literals;

namespace {

msg::State make_state(int i) {
  msg::State s;
  s.run_id = "probe";
  s.step = 1000000000000ull + static_cast<uint64_t>(i);
  s.sim_time = 0.05 * i;
  s.seed = 7;
  s.block = static_cast<uint32_t>(i / 10 + 1);
  s.trial = static_cast<uint32_t>(i % 10 + 1);
  s.trial_step = static_cast<uint32_t>(i);
  s.trial_start = (i % 3) == 0;
  s.trial_end = (i % 5) == 0;
  s.terminal = (i % 7) == 0;
  s.x = {std::sin(i * 0.1), -1.0 * i};
  if (i % 2) s.x_prev = {0.25, -0.5};  // empty sequence on even samples
  s.u_prev = {3.5 * i};
  s.r_prev = -0.125 * i;
  s.xdot_prev = {1e300, -1e-300};
  s.sub_environment = i % 2 ? "cyan" : "";
  return s;
}

msg::Responsibility make_resp(int i) {
  msg::Responsibility r;
  r.run_id = "probe";
  r.step = static_cast<uint64_t>(i);
  r.sim_time = 0.05 * i;
  r.layer = "rl";
  r.module_ids = {"A", "B", "", "D with spaces"};
  r.responsibility = {0.1, 0.2, 0.3, 0.4};
  r.prior = {0.25, 0.25, 0.25, 0.25};
  r.log_likelihood = {-1.0, -2.0, -3.0, -1e9};
  r.error = {};
  r.next_prior = {static_cast<double>(i)};
  return r;
}

[[noreturn]] void usage(const std::string& m) {
  std::cerr << "mosaic_dds_probe: " << m << "\nusage: mosaic_dds_probe pub|sub --dds VENDOR [--domain D] [--ns NS] "
               "[--count N] [--qos PROFILE] [--timeout S] [--security DIR --identity NAME] [--shared-memory] [--block]\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) usage("say pub or sub");
  const std::string mode = argv[1];
  std::string vendor, ns = "probe", qos_name = "control", security, identity, topic;
  int domain = 0, count = 20;
  bool shared_memory = false, block = false;
  double timeout = 20.0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--dds") vendor = next();
    else if (a == "--domain") domain = std::stoi(next());
    else if (a == "--ns") ns = next();
    else if (a == "--count") count = std::stoi(next());
    else if (a == "--qos") qos_name = next();
    else if (a == "--timeout") timeout = std::stod(next());
    else if (a == "--security") security = next();
    else if (a == "--identity") identity = next();
    else if (a == "--shared-memory") shared_memory = true;
    else if (a == "--block") block = true;
    else if (a == "--topic") topic = next();
    else usage("unknown option '" + a + "'");
  }
  if (mode != "pub" && mode != "sub" && mode != "ping" && mode != "pong" && mode != "intrude" && mode != "watch")
    usage("say pub, sub, ping, pong, intrude or watch");
  if (mode == "watch" && topic.empty()) usage("watch needs --topic T");
  if (!security.empty() && identity.empty()) usage("--security needs --identity NAME");
  try {
    const auto qos = bridge::qos_profile(qos_name);
    if (!qos) usage("unknown QoS profile '" + qos_name + "'");
    bridge::TransportConfig tc;
    tc.domain_id = domain;
    tc.shared_memory = shared_memory;
    if (!security.empty()) tc.security = bridge::security_files(security, identity);
    auto backend = bridge::load_backend(bridge::select_vendor(vendor), tc);
    bridge::Node node(backend, ns, "probe_" + mode);
    std::atomic<bool> incompatible{false};
    node.on_qos_incompatible([&](const std::string& topic, const std::string& policy) {
      std::printf("incompatible qos: %s %s\n", topic.c_str(), policy.c_str());
      std::fflush(stdout);
      incompatible = true;
    });
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    if (mode == "intrude") {
      // The lock-step QoS of the run's topics (reliable, volatile, keep-all).
      const auto lockstep = bridge::qos_profile("lockstep");
      std::shared_ptr<bridge::Publisher<msg::Action>> action;
      try {
        action = node.create_publisher<msg::Action>("action", lockstep ? *lockstep : *qos);
      } catch (const std::exception& e) {
        std::printf("intruder: action writer refused: %s\n", e.what());
      }
      std::atomic<long> states{0}, written{0};
      auto in = node.create_subscription<msg::State>("state", lockstep ? *lockstep : *qos, [&](const msg::State& s) {
        ++states;
        if (!action) return;
        msg::Action a;
        a.run_id = s.run_id;
        a.step = s.step;
        a.sim_time = s.sim_time;
        a.u = {10.0};
        action->publish(a);
        ++written;
      });
      int most_writers = 0, most_readers = 0;
      while (std::chrono::steady_clock::now() < deadline) {
        node.executor().spin_some(20ms);
        most_writers = std::max(most_writers, in->matched_writers());
        if (action) most_readers = std::max(most_readers, action->matched_readers());
      }
      std::printf("intruder: states %ld, state writers matched %d, action readers matched %d, actions written %ld\n",
                  states.load(), most_writers, most_readers, written.load());
      return 0;
    }
    if (mode == "watch") {
      const auto lockstep = bridge::qos_profile("lockstep");
      long samples = 0, gaps = 0;
      uint64_t first = 0, last = 0;
      std::string layer;
      size_t modules = 0;
      auto in = node.create_subscription<msg::Responsibility>(topic, lockstep ? *lockstep : *qos, [&](const msg::Responsibility& r) {
        if (samples == 0) first = r.step;
        else if (r.step != last + 1) ++gaps;
        last = r.step;
        layer = r.layer;
        modules = r.responsibility.size();
        ++samples;
      });
      bool seen = false;  // the run's writer: matched once, then gone
      while (std::chrono::steady_clock::now() < deadline) {
        node.executor().spin_some(20ms);
        const int writers = in->matched_writers();
        if (writers > 0) seen = true;
        if (seen && writers == 0) break;
      }
      node.executor().spin_some(100ms);
      std::printf("watch: samples %ld steps %llu..%llu gaps %ld layer %s modules %zu\n", samples,
                  static_cast<unsigned long long>(first), static_cast<unsigned long long>(last), gaps, layer.c_str(), modules);
      return 0;
    }
    if (mode == "ping" || mode == "pong") {
      const bool ping = mode == "ping";
      auto out = node.create_publisher<msg::State>(ping ? "ping" : "pong", *qos);
      std::atomic<uint64_t> last{~0ull};
      std::shared_ptr<bridge::Publisher<msg::State>> echo = out;
      auto in = node.create_subscription<msg::State>(ping ? "pong" : "ping", *qos, [&, echo](const msg::State& s) {
        if (ping) last = s.step;
        else echo->publish(s);
      });
      while (out->matched_readers() < 1 || in->matched_writers() < 1) {
        if (std::chrono::steady_clock::now() > deadline) return 1;
        std::this_thread::sleep_for(10ms);
      }
      if (!ping) {
        while (std::chrono::steady_clock::now() < deadline && out->matched_readers() > 0) node.executor().spin_some(50ms);
        return 0;
      }
      std::vector<double> rtt;
      msg::State s = make_state(1);
      for (int i = 0; i < count + 100; ++i) {  // the first 100 warm up
        s.step = static_cast<uint64_t>(i);
        const auto t0 = std::chrono::steady_clock::now();
        out->publish(s);
        while (last.load() != s.step) {
          node.executor().spin_some(block ? std::chrono::microseconds(50000) : std::chrono::microseconds(0));
          if (std::chrono::steady_clock::now() > deadline) return 1;
        }
        if (i >= 100) rtt.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      }
      std::sort(rtt.begin(), rtt.end());
      std::printf("round trip median %.1f us (p10 %.1f, p90 %.1f) over %d samples\n", rtt[rtt.size() / 2], rtt[rtt.size() / 10],
                  rtt[rtt.size() * 9 / 10], count);
      return 0;
    }
    if (mode == "pub") {
      auto ps = node.create_publisher<msg::State>("state", *qos);
      auto pr = node.create_publisher<msg::Responsibility>("responsibility", *qos);
      // The reader says when it sees us from its side too; a writer-side match
      // alone can come first, and samples sent then would be dropped.
      std::atomic<bool> ready{false};
      auto rs = node.create_subscription<msg::Action>("ready", *bridge::qos_profile("latched"),
                                                      [&](const msg::Action&) { ready = true; });
      while ((ps->matched_readers() < 1 || pr->matched_readers() < 1 || !ready) && !incompatible) {
        node.executor().spin_some(std::chrono::milliseconds(0));
        if (std::chrono::steady_clock::now() > deadline) {
          std::cerr << "mosaic_dds_probe pub: no reader matched on " << ps->topic() << " within " << timeout << " s\n";
          return 1;
        }
        std::this_thread::sleep_for(10ms);
      }
      if (incompatible) {
        std::this_thread::sleep_for(3s);  // stay, so the peer's discovery sees us and reports it too
        return 3;
      }
      for (int i = 0; i < count; ++i) {
        ps->publish(make_state(i));
        pr->publish(make_resp(i));
      }
      // Stay until every matched reader has acknowledged every sample: then
      // the samples are in its cache, and it takes them whether we are still
      // here or not. Not "until the reader has left": when a writer sees a
      // reader leave depends on the vendor pair (a Fast DDS writer kept a
      // Cyclone reader until its lease ran out, 10 s, see GenerateKeyhash in
      // cyclone_backend.cpp).
      node.backend().flush(std::max(0.0, std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count()));
      std::printf("published %d\n", count);
      return 0;
    }
    int states = 0, resps = 0, bad = 0;
    auto ss = node.create_subscription<msg::State>("state", *qos, [&](const msg::State& s) {
      if (!(s == make_state(states))) ++bad;
      ++states;
    });
    auto sr = node.create_subscription<msg::Responsibility>("responsibility", *qos, [&](const msg::Responsibility& r) {
      if (!(r == make_resp(resps))) ++bad;
      ++resps;
    });
    auto ready = node.create_publisher<msg::Action>("ready", *bridge::qos_profile("latched"));
    bool announced = false;
    while ((states < count || resps < count) && !incompatible) {
      if (!announced && ss->matched_writers() > 0 && sr->matched_writers() > 0) {
        ready->publish(msg::Action{});  // latched: reaches the writer whenever it matches
        announced = true;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        std::cerr << "mosaic_dds_probe sub: got " << states << " State and " << resps << " Responsibility of " << count
                  << " on " << ss->topic() << " (" << ss->matched_writers() << " writers matched)\n";
        return 1;
      }
      node.executor().spin_some(50ms);
    }
    if (incompatible) {
      std::this_thread::sleep_for(3s);  // stay, so the peer's discovery sees us and reports it too
      return 3;
    }
    std::printf("received %d %d mismatched %d\n", states, resps, bad);
    return bad == 0 ? 0 : 4;
  } catch (const std::exception& e) {
    std::cerr << "mosaic_dds_probe: " << e.what() << '\n';
    return 2;
  }
}
