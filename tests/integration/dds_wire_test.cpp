// Both DDS backends end to end, across processes on loopback: every vendor
// pairing delivers every field of State and Responsibility (strings, string
// sequences, empty sequences); a best-effort writer against a reliable reader
// is reported on both sides naming the topic and the policy. Each test uses
// its own domain id so ctest -j runs do not see each other, and ends every
// process it starts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "../support/child_process.hpp"
#include "../support/scratch.hpp"

namespace {

using mosaic::testing::slurp;
using mosaic::testing::spawn;
using mosaic::testing::wait_for;
using Proc = mosaic::testing::ChildProcess;

struct Pair {
  const char* pub;
  const char* sub;
  int domain;
};

class DdsPair : public ::testing::TestWithParam<Pair> {};

std::string tmp(const std::string& name) {
  return mosaic::test::scratch(std::string(::testing::TempDir()) + "/mosaic-dds-" + std::to_string(getpid()) + "-" + name).string();
}

}  // namespace

TEST_P(DdsPair, EveryFieldArrivesAcrossProcesses) {
  const Pair p = GetParam();
  const std::string d = std::to_string(p.domain);
  // This test process's own namespace: the same test of another session on
  // this machine (same domain) must not add its samples to ours.
  const std::string ns = "probe_t" + std::to_string(getpid());
  Proc sub = spawn({MOSAIC_DDS_PROBE, "sub", "--dds", p.sub, "--domain", d, "--ns", ns, "--count", "50", "--timeout", "30"},
                   tmp("sub.log"));
  ASSERT_GT(sub.pid, 0);
  Proc pub = spawn({MOSAIC_DDS_PROBE, "pub", "--dds", p.pub, "--domain", d, "--ns", ns, "--count", "50", "--timeout", "30"},
                   tmp("pub.log"));
  ASSERT_GT(pub.pid, 0);
  const int sub_rc = wait_for(sub, 40), pub_rc = wait_for(pub, 40);
  EXPECT_EQ(sub_rc, 0) << slurp(sub.out_file);
  EXPECT_EQ(pub_rc, 0) << slurp(pub.out_file);
  EXPECT_NE(slurp(sub.out_file).find("received 50 50 mismatched 0"), std::string::npos) << slurp(sub.out_file);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DdsPair,
                         ::testing::Values(Pair{"cyclonedds", "cyclonedds", 11}, Pair{"fastdds", "fastdds", 12},
                                           Pair{"fastdds", "cyclonedds", 13}, Pair{"cyclonedds", "fastdds", 14}),
                         [](const auto& info) { return std::string(info.param.pub) + "_to_" + info.param.sub; });

class DdsVendor : public ::testing::TestWithParam<std::pair<const char*, int>> {};

TEST_P(DdsVendor, BestEffortWriterAgainstReliableReaderIsReported) {
  const auto [vendor, domain] = GetParam();
  const std::string d = std::to_string(domain);
  Proc sub = spawn({MOSAIC_DDS_PROBE, "sub", "--dds", vendor, "--domain", d, "--qos", "control", "--timeout", "30"}, tmp("isub.log"));
  Proc pub = spawn({MOSAIC_DDS_PROBE, "pub", "--dds", vendor, "--domain", d, "--qos", "telemetry", "--timeout", "30"}, tmp("ipub.log"));
  const int sub_rc = wait_for(sub, 45), pub_rc = wait_for(pub, 45);
  EXPECT_EQ(sub_rc, 3) << slurp(sub.out_file);
  EXPECT_EQ(pub_rc, 3) << slurp(pub.out_file);
  EXPECT_NE(slurp(sub.out_file).find("incompatible qos: rt/probe/state RELIABILITY"), std::string::npos) << slurp(sub.out_file);
  EXPECT_NE(slurp(pub.out_file).find("incompatible qos: rt/probe/state RELIABILITY"), std::string::npos) << slurp(pub.out_file);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DdsVendor,
                         ::testing::Values(std::make_pair("cyclonedds", 15), std::make_pair("fastdds", 16)),
                         [](const auto& info) { return std::string(info.param.first); });
