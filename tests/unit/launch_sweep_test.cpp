// The launch file's sweep keys (run.pipelines, per_pipeline), the start
// barrier's names of a per_pipeline process, --pipeline shares, and the
// unicast profile keeping the listed interfaces a host has
// (components/framework/launch_file.hpp, run_options.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "../support/text_files.hpp"
#include "framework/launch_file.hpp"
#include "framework/run_options.hpp"

namespace {

namespace fs = std::filesystem;

fs::path write(const std::string& name, const std::string& text) { return mosaic::test::write_text("mosaic-sweep", name, text); }
using mosaic::test::error_of;

}  // namespace

TEST(LaunchSweep, PerPipelineProcessesAreNamedOncePerPipelineAtTheBarrier) {
  const auto f = write("s1.yaml", "run: {pipelines: 3}\nprocesses:\n  - {name: recorder, components: [{plugin: R}]}\n"
                                  "  - {name: seeds, per_pipeline: true, components: [{plugin: P}]}\n");
  const auto lf = mosaic::load_launch_file(f.string());
  EXPECT_EQ(lf.pipelines, 3);
  EXPECT_FALSE(lf.processes[0].per_pipeline);
  EXPECT_TRUE(lf.processes[1].per_pipeline);
  EXPECT_EQ(mosaic::barrier_names(lf, 3), (std::vector<std::string>{"recorder", "seeds_p0", "seeds_p1", "seeds_p2"}));
  EXPECT_EQ(mosaic::barrier_names(lf, 1), (std::vector<std::string>{"recorder", "seeds_p0"}));
  const auto bad = write("s2.yaml", "run: {pipelines: 0}\nprocesses:\n  - {name: a, components: [{plugin: X}]}\n");
  EXPECT_NE(error_of([&] { mosaic::load_launch_file(bad.string()); }).find(":1: run.pipelines: must lie in 1..256"), std::string::npos)
      << error_of([&] { mosaic::load_launch_file(bad.string()); });
  const auto bad2 = write("s3.yaml", "run: {}\nprocesses:\n  - {name: a, per_pipeline: sometimes, components: [{plugin: X}]}\n");
  EXPECT_NE(error_of([&] { mosaic::load_launch_file(bad2.string()); }).find(":3:"), std::string::npos);
}

TEST(LaunchSweep, PipelineSharesAreOneOrARange) {
  int a = -1, b = -1;
  EXPECT_TRUE(mosaic::parse_pipeline_share("2", a, b));
  EXPECT_EQ(a, 2);
  EXPECT_EQ(b, 2);
  EXPECT_TRUE(mosaic::parse_pipeline_share("0-3", a, b));
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, 3);
  for (const char* bad : {"", "-1", "3-1", "a", "1-", "1-2-3", "256", "0-256"}) EXPECT_FALSE(mosaic::parse_pipeline_share(bad, a, b)) << bad;
  EXPECT_EQ(mosaic::check_run_option("--pipeline", "1-2"), "");
  EXPECT_NE(mosaic::check_run_option("--pipeline", "x").find("--pipeline: expected a pipeline j or a range j-k"), std::string::npos);
}

TEST(LaunchSweep, TheUnicastProfileKeepsTheListedInterfacesThisHostHas) {
  mosaic::bridge::TransportConfig tc;
  tc.profile = "unicast";
  tc.interfaces = {"10.201.0.250", "127.0.0.1"};
  EXPECT_EQ(mosaic::keep_local_interfaces(tc), "");
  EXPECT_EQ(tc.interfaces, (std::vector<std::string>{"127.0.0.1"}));
  tc.interfaces = {"10.201.0.250", "10.201.0.251"};
  const std::string e = mosaic::keep_local_interfaces(tc);
  EXPECT_NE(e.find("transport.interfaces: none of 10.201.0.250, 10.201.0.251 is an address of this host (it has "), std::string::npos) << e;
  mosaic::bridge::TransportConfig lan;
  lan.profile = "lan";
  lan.interfaces = {"10.201.0.250"};
  EXPECT_EQ(mosaic::keep_local_interfaces(lan), "");  // lan: the vendors' defaults, the list is not used
}
