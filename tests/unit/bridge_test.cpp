// The bridge's vendor-neutral pieces: vendor selection, ROS 2 topic names,
// QoS presets and the request/offer rules.
#include <gtest/gtest.h>

#include <cstdlib>

#include "mosaic/bridge/node.hpp"

using namespace mosaic::bridge;

TEST(VendorSelection, FlagBeatsMosaicVariableBeatsRmwImplementation) {
  ::unsetenv("MOSAIC_DDS_VENDOR");
  ::unsetenv("RMW_IMPLEMENTATION");
  EXPECT_EQ(select_vendor(""), "cyclonedds");
  ::setenv("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp", 1);
  EXPECT_EQ(select_vendor(""), "fastdds");
  ::setenv("MOSAIC_DDS_VENDOR", "cyclonedds", 1);
  EXPECT_EQ(select_vendor(""), "cyclonedds");
  EXPECT_EQ(select_vendor("fastdds"), "fastdds");
  ::setenv("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp", 1);
  ::unsetenv("MOSAIC_DDS_VENDOR");
  EXPECT_EQ(select_vendor(""), "cyclonedds");
  EXPECT_THROW(select_vendor("opendds"), BridgeError);
  ::setenv("RMW_IMPLEMENTATION", "rmw_connextdds", 1);
  try {
    select_vendor("");
    FAIL();
  } catch (const BridgeError& e) {
    EXPECT_NE(std::string(e.what()).find("RMW_IMPLEMENTATION"), std::string::npos);
  }
  ::unsetenv("RMW_IMPLEMENTATION");
}

TEST(RosNames, TopicsAreMangledTheRos2Way) {
  EXPECT_EQ(ros_topic("run1", "state"), "rt/run1/state");
  EXPECT_EQ(ros_topic("/a/b/", "action"), "rt/a/b/action");
  EXPECT_EQ(ros_topic("", "state"), "rt/state");
}

TEST(QosProfiles, PresetsMatchRmw) {
  const Qos d = *qos_profile("default"), s = *qos_profile("sensor_data"), p = *qos_profile("parameters");
  EXPECT_EQ(d.reliability, Qos::Reliability::reliable);
  EXPECT_EQ(d.depth, 10);
  EXPECT_EQ(s.reliability, Qos::Reliability::best_effort);
  EXPECT_EQ(s.depth, 5);
  EXPECT_EQ(p.depth, 1000);
  EXPECT_EQ(qos_profile("latched")->durability, Qos::Durability::transient_local);
  EXPECT_GT(qos_profile("control")->deadline_seconds, 0.0);
  EXPECT_FALSE(qos_profile("fast").has_value());
}

TEST(QosProfiles, RequestOfferRules) {
  const Qos reliable = *qos_profile("control"), best_effort = *qos_profile("telemetry");
  EXPECT_EQ(incompatible_policies(best_effort, reliable).front(), "RELIABILITY");
  EXPECT_TRUE(incompatible_policies(reliable, best_effort).empty() ||
              incompatible_policies(reliable, best_effort) == std::vector<std::string>{});
  EXPECT_EQ(incompatible_policies(*qos_profile("default"), *qos_profile("latched")), std::vector<std::string>{"DURABILITY"});
}

TEST(Backend, MissingBackendIsAClearError) {
  ::setenv("MOSAIC_BRIDGE_PATH", "/nonexistent", 1);
  try {
    load_backend("opendds", TransportConfig{});
    FAIL();
  } catch (const BridgeError& e) {
    EXPECT_NE(std::string(e.what()).find("opendds"), std::string::npos);
  }
  ::unsetenv("MOSAIC_BRIDGE_PATH");
}
