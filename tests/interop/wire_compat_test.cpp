// Wire compatibility with ROS 2: for every message type and both vendors
// (and both cross pairings), a publisher process writes a sample with every
// field set (long and empty strings, a string sequence holding an empty
// string, extreme doubles, 64-bit integers) and one with every sequence and
// string empty. A reader in this process takes them exactly as they came off
// the wire (Cyclone dds_takecdr, a Fast DDS SerializedPayload) and decodes
// them with a CDR reader driven by the rosidl introspection type support of
// mosaic_msgs, as an rmw without generated code would. Every field must match
// what was published, bit for bit, by name and in IDL order.
//
// This binary is also its own publisher: `mosaic_interop_tests --publish VENDOR DOMAIN NS`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <mosaic_msgs/msg/action.hpp>
#include <mosaic_msgs/msg/detail/action__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/forward_prediction__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/responsibility__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/reward_estimate__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/rl_candidates__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/state__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/trial_summary__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/walker_sample__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/detail/walker_trial__rosidl_typesupport_introspection_cpp.hpp>
#include <mosaic_msgs/msg/forward_prediction.hpp>
#include <mosaic_msgs/msg/responsibility.hpp>
#include <mosaic_msgs/msg/reward_estimate.hpp>
#include <mosaic_msgs/msg/rl_candidates.hpp>
#include <mosaic_msgs/msg/state.hpp>
#include <mosaic_msgs/msg/trial_summary.hpp>
#include <mosaic_msgs/msg/walker_sample.hpp>
#include <mosaic_msgs/msg/walker_trial.hpp>
#include <rosidl_typesupport_introspection_cpp/field_types.hpp>

#include "../support/child_process.hpp"
#include "../support/scratch.hpp"
#include "introspection_cdr.hpp"
#include "mosaic/bridge/node.hpp"
#include "mosaic/msg/all.hpp"

namespace {

namespace rti = rosidl_typesupport_introspection_cpp;
using TypeSupportFn = const rosidl_message_type_support_t* (*)();

#define MOSAIC_INTROSPECTION(Type) ROSIDL_TYPESUPPORT_INTERFACE__MESSAGE_SYMBOL_NAME(rosidl_typesupport_introspection_cpp, mosaic_msgs, msg, Type)

/// The message types for_each_type visits (the test checks it visited them all).
constexpr size_t kTypes = 9;

/// Calls f.template operator()<Neutral, Ros>(introspection) for every message type.
template <class F>
void for_each_type(F&& f) {
  f.template operator()<mosaic::msg::State, mosaic_msgs::msg::State>(&MOSAIC_INTROSPECTION(State));
  f.template operator()<mosaic::msg::Action, mosaic_msgs::msg::Action>(&MOSAIC_INTROSPECTION(Action));
  f.template operator()<mosaic::msg::Responsibility, mosaic_msgs::msg::Responsibility>(&MOSAIC_INTROSPECTION(Responsibility));
  f.template operator()<mosaic::msg::RewardEstimate, mosaic_msgs::msg::RewardEstimate>(&MOSAIC_INTROSPECTION(RewardEstimate));
  f.template operator()<mosaic::msg::ForwardPrediction, mosaic_msgs::msg::ForwardPrediction>(&MOSAIC_INTROSPECTION(ForwardPrediction));
  f.template operator()<mosaic::msg::RlCandidates, mosaic_msgs::msg::RlCandidates>(&MOSAIC_INTROSPECTION(RlCandidates));
  f.template operator()<mosaic::msg::TrialSummary, mosaic_msgs::msg::TrialSummary>(&MOSAIC_INTROSPECTION(TrialSummary));
  f.template operator()<mosaic::msg::WalkerTrial, mosaic_msgs::msg::WalkerTrial>(&MOSAIC_INTROSPECTION(WalkerTrial));
  f.template operator()<mosaic::msg::WalkerSample, mosaic_msgs::msg::WalkerSample>(&MOSAIC_INTROSPECTION(WalkerSample));
}

// ---- the samples: variant 0 sets everything, variant 1 empties every string and sequence.
void fill(std::string& s, const char* name, int, int variant) { s = variant == 0 ? std::string(name) + " \xce\xbb_c" : ""; }
void fill(uint64_t& x, const char*, int i, int variant) { x = 0x0123456789abcdefULL + 7u * i + variant; }
void fill(uint32_t& x, const char*, int i, int variant) { x = 4000000000u + 3u * i + variant; }
void fill(int32_t& x, const char*, int i, int variant) { x = -2000000000 + 5 * i + variant; }
void fill(bool& b, const char*, int i, int variant) { b = (i + variant) % 2 == 0; }
void fill(double& d, const char*, int i, int variant) { d = -1.25e-3 * (i + 1) + 1e6 * variant; }
void fill(std::vector<double>& v, const char*, int i, int variant) {
  if (variant == 0) v = {i + 0.5, -1e300, 5e-324, -0.0, 3.141592653589793};
  else v.clear();
}
void fill(std::vector<std::string>& v, const char*, int, int variant) {
  if (variant == 0) v = {"A1", "", std::string(300, 'x')};
  else v.clear();
}

template <class T>
T make_sample(int variant) {
  T m;
  int i = 0;
  mosaic::msg::for_each_field(m, [&](const char* name, auto& value) { fill(value, name, i++, variant); });
  return m;
}

// ---- the comparison: the decoded rosidl message against what was published.
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Checker {
  std::string diffs;
  void fail(const rti::MessageMember& m, const std::string& what) { diffs += std::string(m.name_) + ": " + what + "\n"; }
  void expect_type(const rti::MessageMember& m, uint8_t id, bool array) {
    if (m.type_id_ != id || m.is_array_ != array) fail(m, "rosidl type " + std::to_string(m.type_id_) + " differs from the IDL's");
  }
  template <class T>
  void scalar(const rti::MessageMember& m, const void* field, const T& sent, uint8_t id) {
    expect_type(m, id, false);
    if (!(*static_cast<const T*>(field) == sent)) fail(m, "value differs");
  }
  void check(const rti::MessageMember& m, const void* f, const std::string& v) { scalar(m, f, v, rti::ROS_TYPE_STRING); }
  void check(const rti::MessageMember& m, const void* f, uint64_t v) { scalar(m, f, v, rti::ROS_TYPE_UINT64); }
  void check(const rti::MessageMember& m, const void* f, uint32_t v) { scalar(m, f, v, rti::ROS_TYPE_UINT32); }
  void check(const rti::MessageMember& m, const void* f, int32_t v) { scalar(m, f, v, rti::ROS_TYPE_INT32); }
  void check(const rti::MessageMember& m, const void* f, bool v) { scalar(m, f, v, rti::ROS_TYPE_BOOLEAN); }
  void check(const rti::MessageMember& m, const void* f, double v) {
    expect_type(m, rti::ROS_TYPE_DOUBLE, false);
    if (!same_bits(*static_cast<const double*>(f), v)) fail(m, "value differs");
  }
  template <class E>
  void sequence(const rti::MessageMember& m, const void* f, const std::vector<E>& v, uint8_t id) {
    expect_type(m, id, true);
    if (m.size_function(f) != v.size()) return fail(m, "length " + std::to_string(m.size_function(f)) + ", sent " + std::to_string(v.size()));
    for (size_t k = 0; k < v.size(); ++k) {
      const E& got = *static_cast<const E*>(m.get_const_function(f, k));
      bool same;
      if constexpr (std::is_same_v<E, double>) same = same_bits(got, v[k]);
      else same = got == v[k];
      if (!same) fail(m, "element " + std::to_string(k) + " differs");
    }
  }
  void check(const rti::MessageMember& m, const void* f, const std::vector<double>& v) { sequence(m, f, v, rti::ROS_TYPE_DOUBLE); }
  void check(const rti::MessageMember& m, const void* f, const std::vector<std::string>& v) { sequence(m, f, v, rti::ROS_TYPE_STRING); }
};

template <class T>
std::string compare(const T& sent, const void* decoded, const rti::MessageMembers& mm) {
  Checker c;
  uint32_t i = 0;
  mosaic::msg::for_each_field(sent, [&](const char* name, const auto& value) {
    if (i >= mm.member_count_) {
      c.diffs += std::string(name) + ": missing from mosaic_msgs\n";
      return;
    }
    const rti::MessageMember& m = mm.members_[i++];
    if (std::string(m.name_) != name) c.diffs += "field " + std::to_string(i - 1) + " is " + m.name_ + " in mosaic_msgs, " + name + " here\n";
    c.check(m, static_cast<const uint8_t*>(decoded) + m.offset_, value);
  });
  if (i != mm.member_count_) c.diffs += "mosaic_msgs has " + std::to_string(mm.member_count_) + " fields, the neutral struct " + std::to_string(i) + "\n";
  return c.diffs;
}

mosaic::bridge::Qos wire_qos() {
  mosaic::bridge::Qos q;  // reliable
  q.durability = mosaic::bridge::Qos::Durability::transient_local;  // the late reader gets both samples
  q.depth = 2;
  return q;
}

mosaic::bridge::TransportConfig loopback(int domain) {
  mosaic::bridge::TransportConfig c;
  c.domain_id = domain;
  return c;
}

std::string topic_of(const std::string& ns, const char* type) { return mosaic::bridge::ros_topic(ns, std::string("wire_") + type); }

/// The publisher process: both samples of every type, then wait to be stopped.
int publish(const std::string& vendor, int domain, const std::string& ns) {
  auto backend = mosaic::bridge::load_backend(vendor, loopback(domain));
  std::vector<std::unique_ptr<mosaic::bridge::WriterHandle>> writers;
  for_each_type([&]<class N, class R>(TypeSupportFn) {
    writers.push_back(backend->create_writer(topic_of(ns, N::kName), N::kName, wire_qos(), nullptr, false));
    for (int variant : {0, 1}) {
      const N sample = make_sample<N>(variant);
      if (!writers.back()->write(&sample)) std::fprintf(stderr, "write %s failed\n", N::kName);
    }
  });
  std::printf("published\n");
  std::fflush(stdout);
  for (int i = 0; i < 600; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));  // SIGTERM ends it
  return 0;
}

struct Pairing {
  const char* writer;
  const char* reader;
  int domain;
};

class WireCompat : public ::testing::TestWithParam<Pairing> {};

TEST_P(WireCompat, EveryTypeDecodesWithRosidlIntrospection) {
  const Pairing p = GetParam();
  const std::string ns = "wire" + std::to_string(getpid());
  const std::string log =
      mosaic::test::scratch(std::string(::testing::TempDir()) + "/mosaic-wire-" + std::to_string(getpid()) + "-" + p.writer + ".log").string();

  // Readers first: transient-local delivers the samples whenever they match.
  auto backend = mosaic::bridge::load_backend(p.reader, loopback(p.domain));
  std::mutex mutex;
  std::map<std::string, std::vector<std::vector<uint8_t>>> received;
  std::vector<std::unique_ptr<mosaic::bridge::ReaderHandle>> readers;
  for_each_type([&]<class N, class R>(TypeSupportFn) {
    const std::string name = N::kName;
    readers.push_back(backend->create_serialized_reader(topic_of(ns, N::kName), N::kName, wire_qos(),
        [&mutex, &received, name](const uint8_t* cdr, size_t n) {
          std::lock_guard<std::mutex> lock(mutex);
          received[name].emplace_back(cdr, cdr + n);
        }, nullptr));
  });

  auto child = mosaic::testing::spawn({"/proc/self/exe", "--publish", p.writer, std::to_string(p.domain), ns}, log);
  ASSERT_GT(child.pid, 0);
  const auto complete = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    if (received.size() < kTypes) return false;
    for (const auto& [name, samples] : received)
      if (samples.size() < 2) return false;
    return true;
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!complete() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  mosaic::testing::stop(child);
  readers.clear();
  std::string counts;
  for (const auto& [name, samples] : received) counts += " " + name + ":" + std::to_string(samples.size());
  ASSERT_TRUE(complete()) << "not every type arrived twice within 30 s (received" << counts << "); publisher log:\n"
                          << mosaic::testing::slurp(log);

  int checked = 0;
  for_each_type([&]<class N, class R>(TypeSupportFn introspection) {
    const auto& members = *static_cast<const rti::MessageMembers*>(introspection()->data);
    ASSERT_EQ(members.size_of_, sizeof(R));
    for (int variant : {0, 1}) {
      const auto& bytes = received[N::kName][variant];
      // Plain little-endian CDR (XCDR1), what ROS 2's rmw implementations write and expect.
      ASSERT_GE(bytes.size(), 4u);
      EXPECT_EQ(bytes[0], 0x00) << N::kName;
      EXPECT_EQ(bytes[1], 0x01) << N::kName << ": encapsulation " << int(bytes[1]) << ", expected CDR_LE";
      R decoded;
      ASSERT_NO_THROW(mosaic::interop::decode_cdr(bytes.data(), bytes.size(), members, &decoded))
          << N::kName << " variant " << variant;
      EXPECT_EQ(compare(make_sample<N>(variant), &decoded, members), "") << N::kName << " variant " << variant;
      ++checked;
    }
  });
  EXPECT_EQ(checked, static_cast<int>(2 * kTypes));
}

INSTANTIATE_TEST_SUITE_P(Vendors, WireCompat,
                         ::testing::Values(Pairing{"cyclonedds", "cyclonedds", 21}, Pairing{"fastdds", "fastdds", 22},
                                           Pairing{"fastdds", "cyclonedds", 23}, Pairing{"cyclonedds", "fastdds", 24}),
                         [](const auto& info) { return std::string(info.param.writer) + "_to_" + info.param.reader; });

// The decoder itself: a hand-made XCDR1 sample, and a truncated one.
TEST(IntrospectionCdr, DecodesAHandMadeSampleAndRejectsATruncatedOne) {
  // Action{run_id "r", step 5, sim_time 0.25, u {1.5}}, little-endian XCDR1.
  std::vector<uint8_t> b = {0x00, 0x01, 0x00, 0x00,              // encapsulation CDR_LE
                            0x02, 0, 0, 0, 'r', 0, 0, 0,         // string length 2, "r\0", pad to 8
                            0x05, 0, 0, 0, 0, 0, 0, 0};          // uint64 step at offset 8
  const double t = 0.25, u = 1.5;
  const uint8_t* tb = reinterpret_cast<const uint8_t*>(&t);
  b.insert(b.end(), tb, tb + 8);                                 // sim_time at 16
  b.insert(b.end(), {0x01, 0, 0, 0, 0, 0, 0, 0});                // sequence length 1 at 24, pad to 32
  const uint8_t* ub = reinterpret_cast<const uint8_t*>(&u);
  b.insert(b.end(), ub, ub + 8);
  const auto& members = *static_cast<const rti::MessageMembers*>(MOSAIC_INTROSPECTION(Action)()->data);
  mosaic_msgs::msg::Action a;
  mosaic::interop::decode_cdr(b.data(), b.size(), members, &a);
  EXPECT_EQ(a.run_id, "r");
  EXPECT_EQ(a.step, 5u);
  EXPECT_EQ(a.sim_time, 0.25);
  ASSERT_EQ(a.u.size(), 1u);
  EXPECT_EQ(a.u[0], 1.5);
  mosaic_msgs::msg::Action cut;
  EXPECT_THROW(mosaic::interop::decode_cdr(b.data(), b.size() - 3, members, &cut), mosaic::interop::CdrError);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 5 && std::string(argv[1]) == "--publish") return publish(argv[2], std::stoi(argv[3]), argv[4]);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
