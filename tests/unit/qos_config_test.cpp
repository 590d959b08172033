// QoS from YAML: the shipped profile file equals the built-in profiles, a
// profile's base and every policy are read, bad values name file and line,
// ROS 2-shaped qos_overrides change only what they name (publisher or
// subscription, run-wide then per component), and the launch file's
// transport map.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../support/text_files.hpp"
#include "framework/launch_file.hpp"
#include "framework/qos_config.hpp"
#include "mosaic/bridge/node.hpp"

namespace {

namespace fs = std::filesystem;
using mosaic::bridge::Qos;

fs::path write(const std::string& name, const std::string& text) { return mosaic::test::write_text("mosaic-qos", name, text); }
using mosaic::test::error_of;

TEST(QosFile, ShippedFileEqualsTheBuiltInProfiles) {
  const auto f = mosaic::load_qos_file(MOSAIC_SOURCE_DIR "/launch_scripts/qos.yaml");
  std::vector<std::string> names;
  for (const auto& [name, q] : f.profiles) {
    names.push_back(name);
    const auto builtin = mosaic::bridge::builtin_qos_profile(name);
    ASSERT_TRUE(builtin) << name << " is not built in";
    EXPECT_EQ(q, *builtin) << name;
  }
  auto builtins = mosaic::bridge::qos_profile_names();
  EXPECT_EQ(names, builtins);
}

TEST(QosFile, BaseAndEveryPolicy) {
  const auto p = write("profiles.yaml",
                       "qos_profiles:\n"
                       "  mine: {base: sensor_data, depth: 20, deadline: {sec: 1, nsec: 500000000}, lifespan: 0.25,\n"
                       "         liveliness: manual_by_topic, liveliness_lease_duration: 2}\n"
                       "  theirs: {base: mine, reliability: reliable, durability: transient_local, history: keep_all}\n");
  const auto f = mosaic::load_qos_file(p.string());
  const Qos mine = f.profiles.at("mine");
  EXPECT_EQ(mine.reliability, Qos::Reliability::best_effort);  // from sensor_data
  EXPECT_EQ(mine.depth, 20);
  EXPECT_DOUBLE_EQ(mine.deadline_seconds, 1.5);
  EXPECT_DOUBLE_EQ(mine.lifespan_seconds, 0.25);
  EXPECT_EQ(mine.liveliness, Qos::Liveliness::manual_by_topic);
  EXPECT_DOUBLE_EQ(mine.liveliness_lease_seconds, 2.0);
  const Qos theirs = f.profiles.at("theirs");
  EXPECT_EQ(theirs.reliability, Qos::Reliability::reliable);
  EXPECT_EQ(theirs.durability, Qos::Durability::transient_local);
  EXPECT_EQ(theirs.history, Qos::History::keep_all);
  EXPECT_EQ(theirs.depth, 20);  // from mine
}

TEST(QosFile, BadInputNamesFileLineAndProblem) {
  const auto bad_value = write("bad1.yaml", "qos_profiles:\n  a: {depth: 3}\n  b: {reliability: sometimes}\n");
  const std::string e1 = error_of([&] { mosaic::load_qos_file(bad_value.string()); });
  EXPECT_NE(e1.find(bad_value.string() + ":3:"), std::string::npos) << e1;
  EXPECT_NE(e1.find("expected one of reliable, best_effort, got 'sometimes'"), std::string::npos) << e1;
  const auto bad_key = write("bad2.yaml", "qos_profiles:\n  a:\n    colour: red\n");
  const std::string e2 = error_of([&] { mosaic::load_qos_file(bad_key.string()); });
  EXPECT_NE(e2.find(":3:"), std::string::npos) << e2;
  EXPECT_NE(e2.find("unknown key 'qos_profiles.a.colour'"), std::string::npos) << e2;
  const auto bad_base = write("bad3.yaml", "qos_profiles:\n  a: {base: nonesuch}\n");
  EXPECT_NE(error_of([&] { mosaic::load_qos_file(bad_base.string()); }).find("unknown profile 'nonesuch'"), std::string::npos);
  const auto relative = write("bad4.yaml", "qos_overrides:\n  pendulum/state: {publisher: {depth: 1}}\n");
  EXPECT_NE(error_of([&] { mosaic::load_qos_file(relative.string()); }).find("must be fully qualified"), std::string::npos);
  const auto negative = write("bad5.yaml", "qos_profiles:\n  a: {deadline: -1}\n");
  EXPECT_NE(error_of([&] { mosaic::load_qos_file(negative.string()); }).find("must be a duration >= 0"), std::string::npos);
}

TEST(QosOverrides, ChangeOnlyTheNamedSideAndPolicies) {
  const auto overrides = mosaic::parse_qos_overrides(
      YAML::Load("/pendulum/state:\n  publisher: {reliability: best_effort, depth: 3}\n"
                 "/pendulum/action:\n  subscription: {deadline: {sec: 2, nsec: 0}}\n"),
      "test");
  const Qos control = *mosaic::bridge::qos_profile("control");
  const Qos pub = overrides.for_publisher("/pendulum/state", control);
  EXPECT_EQ(pub.reliability, Qos::Reliability::best_effort);
  EXPECT_EQ(pub.depth, 3);
  EXPECT_EQ(pub.durability, control.durability);
  EXPECT_DOUBLE_EQ(pub.deadline_seconds, control.deadline_seconds);
  EXPECT_EQ(overrides.for_subscription("/pendulum/state", control), control);
  EXPECT_EQ(overrides.for_publisher("/pendulum/other", control), control);
  EXPECT_DOUBLE_EQ(overrides.for_subscription("/pendulum/action", control).deadline_seconds, 2.0);
}

TEST(QosOverrides, ComponentOverRunOverFile) {
  const auto qos = write("run-qos.yaml",
                         "qos_overrides:\n  /p/state: {publisher: {depth: 1, lifespan: 9}}\n");
  const auto lf_path = write("launch.yaml",
                             "run:\n  namespace: p\n  qos: " + qos.string() +
                                 "\n  qos_overrides:\n    /p/state: {publisher: {depth: 2}}\n"
                                 "processes:\n  - name: all\n    components:\n"
                                 "      - plugin: X\n        name: a\n"
                                 "        ros__parameters:\n          answer: 42\n"
                                 "          qos_overrides:\n            /p/state: {publisher: {depth: 3}}\n"
                                 "      - {plugin: Y, name: b}\n");
  const auto lf = mosaic::load_launch_file(lf_path.string());
  const auto& a = lf.processes[0].components[0];
  const auto& b = lf.processes[0].components[1];
  const Qos base = *mosaic::bridge::qos_profile("default");
  EXPECT_EQ(a.qos_overrides.for_publisher("/p/state", base).depth, 3);          // component
  EXPECT_DOUBLE_EQ(a.qos_overrides.for_publisher("/p/state", base).lifespan_seconds, 9.0);  // file, kept
  EXPECT_EQ(b.qos_overrides.for_publisher("/p/state", base).depth, 2);          // run
  EXPECT_FALSE(a.parameters["qos_overrides"]);  // taken out: the component never sees it
  EXPECT_EQ(a.parameters["answer"].as<int>(), 42);
}

TEST(LaunchTransport, ProfileNameOrMap) {
  const auto named = write("t1.yaml", "run: {transport: lan}\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  EXPECT_EQ(mosaic::load_launch_file(named.string()).transport.profile, "lan");
  const auto map = write("t2.yaml",
                         "run:\n  transport: {profile: unicast, interfaces: [10.0.0.5], peers: [10.0.0.6, 10.0.0.7], shared_memory: true}\n"
                         "processes:\n  - {name: a, components: [{plugin: X}]}\n");
  const auto t = mosaic::load_launch_file(map.string()).transport;
  EXPECT_EQ(t.profile, "unicast");
  EXPECT_EQ(t.interfaces, std::vector<std::string>{"10.0.0.5"});
  EXPECT_EQ(t.peers, (std::vector<std::string>{"10.0.0.6", "10.0.0.7"}));
  EXPECT_TRUE(t.shared_memory);
  const auto bad_ip = write("t3.yaml", "run:\n  transport:\n    peers: [10.0.0.300]\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  const std::string e = error_of([&] { mosaic::load_launch_file(bad_ip.string()); });
  EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("'10.0.0.300' is not an IPv4 address"), std::string::npos) << e;
  const auto lan_peers = write("t4.yaml", "run:\n  transport: {profile: lan, peers: [10.0.0.1]}\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  EXPECT_NE(error_of([&] { mosaic::load_launch_file(lan_peers.string()); }).find("with profile unicast"), std::string::npos);
  const auto bad_profile = write("t5.yaml", "run: {transport: wifi}\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  EXPECT_NE(error_of([&] { mosaic::load_launch_file(bad_profile.string()); }).find("expected loopback, unicast or lan"), std::string::npos);
}

TEST(QosProfiles, LivelinessRequestOffer) {
  Qos offered, requested;
  requested.liveliness = Qos::Liveliness::manual_by_topic;
  EXPECT_EQ(mosaic::bridge::incompatible_policies(offered, requested), std::vector<std::string>{"LIVELINESS"});
  offered.liveliness = Qos::Liveliness::manual_by_topic;
  EXPECT_TRUE(mosaic::bridge::incompatible_policies(offered, requested).empty());
  requested.liveliness_lease_seconds = 1.0;  // offered infinite lease cannot serve a 1 s request
  EXPECT_EQ(mosaic::bridge::incompatible_policies(offered, requested), std::vector<std::string>{"LIVELINESS"});
  offered.liveliness_lease_seconds = 0.5;
  EXPECT_TRUE(mosaic::bridge::incompatible_policies(offered, requested).empty());
}

}  // namespace

#include "framework/lockstep.hpp"

TEST(Pipelines, SeedsAreDealtContiguouslyAndCompletely) {
  // 10 seeds from 3 over 4 pipelines: 3 + 3 + 2 + 2.
  const std::vector<std::pair<int, int>> expected = {{3, 3}, {6, 3}, {9, 2}, {11, 2}};
  for (int j = 0; j < 4; ++j) EXPECT_EQ(mosaic::pipeline_seeds(3, 10, j, 4), expected[j]) << j;
  EXPECT_EQ(mosaic::pipeline_seeds(0, 2, 1, 2), std::make_pair(1, 1));
  EXPECT_EQ(mosaic::pipeline_topic("trial_summary", 1, 2), "p1/trial_summary");
  EXPECT_EQ(mosaic::pipeline_topic("trial_summary", 0, 1), "trial_summary");
}

TEST(LaunchRestart, OnFailurePerProcessAndALimitPerRun) {
  const auto ok = write("r1.yaml", "run: {restart_limit: 5}\nprocesses:\n  - {name: a, restart: on-failure, components: [{plugin: X}]}\n"
                                   "  - {name: b, components: [{plugin: Y}]}\n  - {name: c, restart: rejoin, components: [{plugin: Z}]}\n");
  const auto lf = mosaic::load_launch_file(ok.string());
  EXPECT_EQ(lf.restart_limit, 5);
  EXPECT_TRUE(lf.processes[0].restart_on_failure);
  EXPECT_FALSE(lf.processes[0].rejoin);
  EXPECT_FALSE(lf.processes[1].restart_on_failure);  // never, by default
  EXPECT_FALSE(lf.processes[1].rejoin);
  EXPECT_FALSE(lf.processes[2].restart_on_failure);  // rejoin: this process alone, not the run
  EXPECT_TRUE(lf.processes[2].rejoin);
  const auto bad = write("r2.yaml", "run: {}\nprocesses:\n  - {name: a, restart: always, components: [{plugin: X}]}\n");
  const std::string e = error_of([&] { mosaic::load_launch_file(bad.string()); });
  EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("restart: expected never, on-failure or rejoin, got 'always'"), std::string::npos) << e;
  const auto limit = write("r3.yaml", "run: {restart_limit: 1000}\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  EXPECT_NE(error_of([&] { mosaic::load_launch_file(limit.string()); }).find("restart_limit: must lie in 0..100"), std::string::npos);
}

TEST(QosFile, AMapWhereANameBelongsNamesFileAndLine) {
  // Found by fuzz_qos_file: yaml-cpp's BadConversion for a `? ` (map) key named neither the file nor the key.
  const auto f = write("mapkey.yaml", "qos_profiles:\n  fast:\n    base: lockstep\n  ? {history: keep_all}\n  : {depth: 1}\n");
  const std::string e = error_of([&] { mosaic::load_qos_file(f.string()); });
  EXPECT_EQ(e, f.string() + ":4: qos_profiles: expected a name, not a map");
}

TEST(LaunchFile, AQosFileNameTheFileSystemRefusesIsTheLaunchFilesError) {
  // Found by fuzz.launch_file: a qos: name longer than a file name may be
  // (255 bytes) made std::filesystem throw its own error, naming no file.
  const auto f = write("long_qos.yaml", "run:\n  qos: " + std::string(300, 'q') + ".yaml\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  const std::string e = error_of([&] { mosaic::load_launch_file(f.string()); });
  EXPECT_EQ(e.rfind(f.string() + ":2:", 0), 0u) << e;
  EXPECT_NE(e.find("qos: cannot read '"), std::string::npos) << e;
  EXPECT_NE(e.find("(File name too long)"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}
