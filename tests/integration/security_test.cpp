// DDS Security (issue 14, item 2) on loopback: credentials made by
// launch_scripts/make_security for this test's own namespace, then
//  - the distributed pendulum run with --security gives the library runner's
//    trials.csv (which the plain runs give too: lockstep_test.cpp), on Cyclone
//    DDS and on Fast DDS, with EC and RSA identities;
//  - a participant without credentials, publishing Action(k) with u = +10
//    for each State(k) it reads (mosaic_dds_probe intrude), matches no
//    writer or reader of the run and reads no State, and the run's
//    trials.csv is unchanged;
//  - the authenticated `outsider` identity (may read state, may publish
//    nothing) reads State but its Action writer is refused;
//  - tshark on lo sees the namespace and a State sample's run_id in the
//    plain run's packets and in none of the secure run's (skipped with a
//    message when not root or tshark is missing);
//  - a secure mixed-vendor launch is refused with one line naming the reason;
//  - one of the runs takes its credentials from the launch file's run.security;
//  - a process whose identity the folder lacks stops naming the file;
//  - a per_pipeline group's containers (seeds_p<j> of pendulum_sweep.yaml)
//    run as the group's identity (`seeds`), and a secure sweep of three
//    pipelines gives the library runner's trials.csv.
// Each test has its own domain (90-97, 36) and namespace, and ends every process it starts.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "../support/child_process.hpp"
#include "../support/shell.hpp"

namespace fs = std::filesystem;

namespace {

using mosaic::test::count_processes;
using mosaic::test::sh;
using mosaic::test::slurp;
using Proc = mosaic::testing::ChildProcess;

const std::string kSource = MOSAIC_SOURCE_DIR;
fs::path temp(const std::string& name) { return mosaic::test::temp("mosaic-security", name); }

/// The namespace of this test process's runs (two sessions on one machine must not meet).
const std::string& ns() {
  static const std::string n = "pendulum_s" + std::to_string(getpid());
  return n;
}

/// Credentials for ns() with `key` (ec or rsa) identities, made once per key.
fs::path credentials(const std::string& key) {
  static std::map<std::string, fs::path> made;
  if (made.count(key)) return made[key];
  const fs::path dir = temp("creds-" + key) / "creds";
  const std::string log = dir.string() + ".log";
  EXPECT_EQ(sh(kSource + "/launch_scripts/make_security " + dir.string() + " --key " + key + " --ns " + ns() + " --launch " +
               kSource + "/launch_scripts/pendulum_distributed.yaml --launch " + kSource + "/launch_scripts/pendulum_sweep.yaml > " + log +
               " 2>&1"),
            0)
      << slurp(log);
  return made[key] = dir;
}

/// The library runner's trials.csv for --quick --seeds 1, computed once.
const std::string& reference() {
  static const std::string ref = [] {
    const fs::path out = temp("reference");
    EXPECT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 1 --out " +
                 out.string() + " > /dev/null"),
              0);
    return slurp(out / "trials.csv");
  }();
  return ref;
}

std::string launch_command(const std::string& file, const std::string& extra, int domain, const fs::path& out) {
  const std::string path = fs::path(file).is_absolute() ? file : kSource + "/launch_scripts/" + file;
  return "timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + path + " --quick --seeds 1 --domain " +
         std::to_string(domain) + " --ns " + ns() + " --out " + out.string() + " " + extra + " > " + (out / "launch.log").string() +
         " 2>&1";
}

/// A secure distributed run equals the library runner's trials.csv.
void expect_secure_run_identical(const std::string& extra, int domain, const std::string& file = "pendulum_distributed.yaml") {
  const fs::path out = temp("run-" + std::to_string(domain));
  ASSERT_EQ(sh(launch_command(file, extra, domain, out)), 0) << slurp(out / "launch.log");
  const std::string log = slurp(out / "launch.log");
  EXPECT_NE(log.find("DDS Security as 'plant'"), std::string::npos) << log;
  EXPECT_NE(log.find("DDS Security as 'arbiter'"), std::string::npos) << log;
  ASSERT_FALSE(reference().empty());
  EXPECT_EQ(slurp(out / "trials.csv"), reference()) << extra;
  EXPECT_NE(slurp(out / "summary.json").find("\"deadline_misses\": 0"), std::string::npos);
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain)), 0);
}

Proc intruder(const std::string& vendor, int domain, const std::string& security, const std::string& log, double seconds) {
  std::vector<std::string> args = {MOSAIC_DDS_PROBE, "intrude", "--dds", vendor, "--domain", std::to_string(domain), "--ns", ns(),
                                   "--timeout", std::to_string(seconds)};
  if (!security.empty()) args.insert(args.end(), {"--security", security, "--identity", "outsider"});
  return mosaic::testing::spawn(args, log);
}

}  // namespace

TEST(Security, DistributedOnCycloneDdsWithEcIdentitiesMatchesThePlainRun) {
  expect_secure_run_identical("--dds cyclonedds --security " + credentials("ec").string(), 90);
}

TEST(Security, DistributedOnFastDdsWithEcIdentitiesMatchesThePlainRun) {
  expect_secure_run_identical("--dds fastdds --security " + credentials("ec").string(), 91);
}

// This one through the launch file's run.security (relative to the file).
TEST(Security, DistributedOnCycloneDdsWithRsaIdentitiesMatchesThePlainRun) {
  const fs::path creds = credentials("rsa");
  std::string text = slurp(kSource + "/launch_scripts/pendulum_distributed.yaml");
  for (const auto& [a, b] : {std::pair<std::string, std::string>{"  transport: loopback", "  transport: loopback\n  security: creds"},
                             {"parameters: pendulum.yaml", "parameters: " + kSource + "/launch_scripts/pendulum.yaml"},
                             {"qos: qos.yaml", "qos: " + kSource + "/launch_scripts/qos.yaml"}}) {
    const auto at = text.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    text.replace(at, a.size(), b);
  }
  const fs::path file = creds.parent_path() / "secure_distributed.yaml";
  std::ofstream(file) << text;
  expect_secure_run_identical("--dds cyclonedds", 92, file.string());
}

TEST(Security, DistributedOnFastDdsWithRsaIdentitiesMatchesThePlainRun) {
  expect_secure_run_identical("--dds fastdds --security " + credentials("rsa").string(), 93);
}

// Strangers beside a secure run, one per vendor: participants without
// credentials see nothing of it; the authenticated outsider reads State but
// may not write Action; the run is the plain run. The control first: beside
// the plain run the same stranger reads State and its Action writer matches
// the plant's reader (issue 14 measured what its Actions then do).
TEST(Security, StrangersNeitherSeeTheRunNorReachThePlant) {
  {
    const fs::path out = temp("strangers-control");
    Proc control = intruder("cyclonedds", 94, "", (out / "plain.log").string(), 8);
    ASSERT_GT(control.pid, 0);
    sh(launch_command("pendulum_distributed.yaml", "--dds cyclonedds --ready-timeout 20", 94, out));
    EXPECT_EQ(mosaic::testing::wait_for(control, 30), 0);
    const std::string got = slurp(out / "plain.log");
    EXPECT_EQ(got.find("intruder: states 0,"), std::string::npos) << got;
    EXPECT_NE(got.find("action readers matched 1,"), std::string::npos) << got;
  }
  for (const std::string vendor : {"cyclonedds", "fastdds"}) {
    const int domain = vendor == "cyclonedds" ? 94 : 95;
    const fs::path out = temp("strangers-" + vendor);
    const std::string creds = credentials("ec").string();
    std::vector<Proc> strangers = {intruder("cyclonedds", domain, "", (out / "plain-cyclonedds.log").string(), 12),
                                   intruder("fastdds", domain, "", (out / "plain-fastdds.log").string(), 12),
                                   intruder(vendor, domain, creds, (out / "outsider.log").string(), 12)};
    for (const auto& s : strangers) ASSERT_GT(s.pid, 0);
    const int rc = sh(launch_command("pendulum_distributed.yaml", "--dds " + vendor + " --security " + creds, domain, out));
    for (auto& s : strangers) EXPECT_EQ(mosaic::testing::wait_for(s, 30), 0) << slurp(s.out_file);
    ASSERT_EQ(rc, 0) << slurp(out / "launch.log");
    EXPECT_EQ(slurp(out / "trials.csv"), reference()) << vendor;
    for (const char* plain : {"plain-cyclonedds.log", "plain-fastdds.log"}) {
      const std::string got = slurp(out / plain);
      EXPECT_NE(got.find("intruder: states 0, state writers matched 0, action readers matched 0"), std::string::npos)
          << vendor << " run, " << plain << ": " << got;
    }
    const std::string outsider = slurp(out / "outsider.log");
    EXPECT_NE(outsider.find("intruder: action writer refused"), std::string::npos) << vendor << ": " << outsider;
    EXPECT_EQ(outsider.find("intruder: states 0,"), std::string::npos) << vendor << ": the outsider read no State: " << outsider;
    EXPECT_NE(outsider.find("action readers matched 0, actions written 0"), std::string::npos) << vendor << ": " << outsider;
    EXPECT_EQ(count_processes("[m]osaic_container.*--domain " + std::to_string(domain)), 0);
    EXPECT_EQ(count_processes("[m]osaic_dds_probe intrude.*--domain " + std::to_string(domain)), 0);
  }
}

namespace {

/// Captures UDP on lo for the run of `extra` on `domain`; the capture's bytes.
std::string capture_run(const std::string& name, const std::string& extra, int domain) {
  const fs::path out = temp("capture-" + name);
  const std::string pcap = (out / "lo.pcap").string();
  // Domain d's RTPS ports: 7400 + 250 d .. 7649 + 250 d (README "Watching a live run").
  const int lo = 7400 + 250 * domain;
  // The first 20 000 packets: discovery, the handshakes and a few thousand
  // control steps (a whole quick run is about 100 MB of packets).
  Proc cap = mosaic::testing::spawn({"/usr/bin/tshark", "-i", "lo", "-c", "20000", "-F", "pcap", "-w", pcap, "-f",
                                     "udp portrange " + std::to_string(lo) + "-" + std::to_string(lo + 249)},
                                    (out / "tshark.log").string());
  EXPECT_GT(cap.pid, 0);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (slurp(out / "tshark.log").find("Capturing on") == std::string::npos && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const int rc = sh(launch_command("pendulum_distributed.yaml", extra, domain, out));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  mosaic::testing::stop(cap, 5);
  EXPECT_EQ(rc, 0) << slurp(out / "launch.log");
  EXPECT_EQ(slurp(out / "trials.csv"), reference()) << name;
  const std::string bytes = slurp(pcap);
  fs::remove(pcap);
  return bytes;
}

/// Packets in a pcap file's bytes (24-byte file header; each record a 16-byte header, its length at offset 8).
size_t packets(const std::string& pcap) {
  size_t n = 0;
  for (size_t at = 24; at + 16 <= pcap.size(); ++n) {
    uint32_t len = 0;
    std::memcpy(&len, pcap.data() + at + 8, 4);
    at += 16 + len;
  }
  return n;
}

size_t count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t at = haystack.find(needle); at != std::string::npos; at = haystack.find(needle, at + 1)) ++n;
  return n;
}

}  // namespace

// What a sniffer on the wire sees. A State sample's run_id is the launch's
// own, "pendulum-" and 16 hex digits (mosaic_launch, MOSAIC_RUN_ID): CDR puts
// it as the length 26 (little-endian uint32, the terminating zero counted)
// and its bytes. The topic names carry
// the run's namespace (discovery). Both are in the plain run's packets (so
// the search works). In the secure run's no State sample is in plaintext, and
// the namespace appears only in the permissions documents
// (<topic>rt/NS/...</topic>): the authentication handshake sends each
// participant's signed permissions in the clear, by design of DDS Security
// (they are signed, not secret); discovery itself is encrypted.
// One case per vendor: the four captured runs (plain and secure on each)
// took 85 s in one case, and beside a CPU-heavy test on the 2 cores it
// passed ctest's 120 s timeout once.
void expect_no_plaintext_on_the_wire(const std::string& vendor) {
  if (geteuid() != 0) GTEST_SKIP() << "capturing on lo needs root";
  if (!fs::exists("/usr/bin/tshark")) GTEST_SKIP() << "tshark is not installed (apt-get install tshark)";
  const std::string run_id("\x1a\x00\x00\x00pendulum-", 13);
  const std::string plain = capture_run("plain-" + vendor, "--dds " + vendor, 96);
  ASSERT_EQ(packets(plain), 20000u) << vendor;  // all of them: the run was under way, not only starting
  EXPECT_NE(plain.find(run_id), std::string::npos) << vendor << ": the plain run's State samples were not found";
  EXPECT_GT(count(plain, ns()), count(plain, "<topic>rt/" + ns())) << vendor << ": the plain run's topic names were not found";
  const std::string secure = capture_run("secure-" + vendor, "--dds " + vendor + " --security " + credentials("ec").string(), 97);
  ASSERT_EQ(packets(secure), 20000u) << vendor;
  EXPECT_EQ(secure.find(run_id), std::string::npos) << vendor << ": a State sample in plaintext";
  EXPECT_EQ(count(secure, ns()), count(secure, "<topic>rt/" + ns())) << vendor << ": the namespace in plaintext outside the permissions";
  EXPECT_GT(count(secure, "<topic>rt/" + ns()), 0u) << vendor << ": no handshake captured";
  EXPECT_EQ(count_processes("[t]shark -i lo"), 0);
}
TEST(Security, NoPlaintextSampleOrTopicNameOnTheWireOnCycloneDds) { expect_no_plaintext_on_the_wire("cyclonedds"); }
TEST(Security, NoPlaintextSampleOrTopicNameOnTheWireOnFastDds) { expect_no_plaintext_on_the_wire("fastdds"); }

// Cyclone DDS 0.10 fails to answer Fast DDS 2.9's handshake for some pairs
// of participants (launch_main.cpp): a secure mixed-vendor launch is refused
// at once with one line naming the processes and the reason, before any
// process starts; --dds (one vendor for all) is accepted.
TEST(Security, ASecureMixedVendorLaunchIsRefusedNamingTheReason) {
  const fs::path out = temp("mixed");
  const std::string log = (out / "launch.log").string();
  const int rc = sh(launch_command("pendulum_mixed_vendor.yaml", "--security " + credentials("ec").string(), 92, out));
  const std::string got = slurp(log);
  EXPECT_EQ(rc, 2) << got;
  EXPECT_NE(got.find("mosaic launch: --security with mixed vendors (plant on fastdds, models on cyclonedds) is refused: "
                     "Cyclone DDS 0.10 cannot answer Fast DDS 2.9's authentication handshake"),
            std::string::npos)
      << got;
  EXPECT_EQ(std::count(got.begin(), got.end(), '\n'), 1) << got;
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain 92"), 0);
}

// A process whose identity the credentials do not have stops before it
// makes a participant, naming the file it looked for (exit 2, one line).
TEST(Security, AProcessWithoutAnIdentityIsRefusedNamingTheFile) {
  const fs::path out = temp("no-identity");
  const std::string log = (out / "container.log").string();
  const std::string creds = credentials("ec").string();
  const int rc = sh("timeout 30 " + std::string(MOSAIC_CONTAINER_BIN) + " --launch " + kSource +
                    "/launch_scripts/pendulum_single_process.yaml --process all --security " + creds +
                    " --quick --seeds 1 --domain 92 --out " + out.string() + " > " + log + " 2>&1");
  const std::string got = slurp(log);
  EXPECT_EQ(rc, 2) << got;
  EXPECT_EQ(got, "mosaic_container: security: " + creds + "/all/cert.pem is not a readable file (no identity 'all' in " + creds +
                     ": make_security makes one per process name)\n");
  EXPECT_FALSE(fs::exists(out / "trials.csv"));
}

// A per_pipeline group is one identity: seeds_p0 .. seeds_p2 all run as
// `seeds` (its grants cover the p<j>/ topics of every pipeline), so the
// credentials do not depend on --pipelines. The secure sweep of three seeds
// over three pipelines and a recorder equals the library runner.
TEST(Security, APerPipelineSweepRunsAsTheGroupsIdentityAndMatchesTheLibraryRunner) {
  const fs::path out = temp("sweep-36");
  ASSERT_EQ(sh(std::string(MOSAIC_PENDULUM_BIN) + " --config " + kSource + "/launch_scripts/pendulum.yaml --quick --seeds 3 --out " +
               (out / "library").string() + " > /dev/null"),
            0);
  const std::string log = (out / "launch.log").string();
  ASSERT_EQ(sh("timeout 150 " + std::string(MOSAIC_LAUNCH_BIN) + " " + kSource +
               "/launch_scripts/pendulum_sweep.yaml --quick --seeds 3 --pipelines 3 --dds cyclonedds --domain 36 --ns " + ns() +
               " --security " + credentials("ec").string() + " --out " + (out / "run").string() + " > " + log + " 2>&1"),
            0)
      << slurp(log);
  const std::string text = slurp(log);
  for (const char* p : {"[seeds_p0]", "[seeds_p1]", "[seeds_p2]"})
    EXPECT_NE(text.find(std::string(p) + " "), std::string::npos) << p << "\n" << text;
  // Every pipeline's container and the recorder say whose credentials they use.
  size_t as_seeds = 0;
  for (size_t at = text.find("DDS Security as 'seeds'"); at != std::string::npos; at = text.find("DDS Security as 'seeds'", at + 1)) ++as_seeds;
  EXPECT_EQ(as_seeds, 3u) << text;
  EXPECT_NE(text.find("DDS Security as 'recorder'"), std::string::npos) << text;
  const std::string expected = slurp(out / "library" / "trials.csv");
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(slurp(out / "run" / "trials.csv"), expected) << "the secure sweep differs from the library runner";
  EXPECT_NE(slurp(out / "run" / "summary.json").find("\"deadline_misses\": 0"), std::string::npos);
  EXPECT_EQ(count_processes("[m]osaic_container.*--domain 36 "), 0);
}
