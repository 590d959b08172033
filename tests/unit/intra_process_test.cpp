// In-process delivery (bridge/node.hpp): a sample published by a callback on
// a subscriber's lane reaches an idle subscriber at once, inside the publish;
// a busy one (further up the stack, or with work queued) gets it queued, in
// arrival order, and never runs two callbacks at a time. A sample published
// outside the executor waits for spin_some. A callback that throws fails its
// own strand only. Pooled samples (lockstep.hpp Replayable::next) reuse their
// storage once nobody holds them, and a StepInbox that holds a sample makes
// the next one a fresh sample. No DDS: a backend with no wire.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "framework/lockstep.hpp"
#include "mosaic/bridge/node.hpp"
#include "mosaic/msg/all.hpp"

using namespace mosaic;
using namespace mosaic::bridge;

namespace {

/// A backend without a wire: no remote reader or writer is matched unless a
/// test says so (remote, of the writers made so far); a test can hand a
/// reader a sample as a vendor thread would (arrive()).
class NoWireBackend final : public Backend {
 public:
  struct Writer final : WriterHandle {
    bool write(const void*) override {
      ++writes;
      return true;
    }
    int matched_readers() const override { return remote.load(); }
    const std::atomic<int>& remote_readers() const override { return remote; }
    std::atomic<int> remote{0};
    int writes = 0;
  };
  struct Reader final : ReaderHandle {
    int matched_writers() const override { return 0; }
  };
  std::string vendor() const override { return "none"; }
  std::vector<std::string> types() const override { return {}; }
  std::unique_ptr<WriterHandle> create_writer(const std::string&, const std::string&, const Qos&, QosIncompatibleHandler, bool) override {
    auto w = std::make_unique<Writer>();
    writers.push_back(w.get());
    return w;
  }
  std::vector<Writer*> writers;  // owned by their Publishers
  std::unique_ptr<ReaderHandle> create_reader(const std::string& topic, const std::string&, const Qos&, SampleHandler on_sample,
                                              QosIncompatibleHandler, bool) override {
    handlers_.emplace_back(topic, std::move(on_sample));
    return std::make_unique<Reader>();
  }
  std::unique_ptr<ReaderHandle> create_serialized_reader(const std::string&, const std::string&, const Qos&, SerializedHandler,
                                                         QosIncompatibleHandler) override {
    return std::make_unique<Reader>();
  }
  void flush(double) override {}
  /// An Action arriving from another participant on `topic` (the wire name).
  void arrive(const std::string& topic, const msg::Action& a) {
    for (auto& [t, h] : handlers_)
      if (t == topic) h([](const void* v, void* n) { *static_cast<msg::Action*>(n) = *static_cast<const msg::Action*>(v); }, &a);
  }

 private:
  std::vector<std::pair<std::string, SampleHandler>> handlers_;
};

msg::Action action(uint64_t step) {
  msg::Action a;
  a.run_id = "t";
  a.step = step;
  a.u = {static_cast<double>(step)};
  return a;
}

Qos qos() { return Qos{}; }

}  // namespace

TEST(IntraProcess, AnIdleSubscriberOnTheLaneRunsInsideThePublish) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip1", "a", ex), b(backend, "ip1", "b", ex);
  std::vector<std::string> log;
  auto to_b = a.create_publisher<msg::Action>("to_b", qos());
  auto sub_b = b.create_subscription<msg::Action>("to_b", qos(), [&](const msg::Action& m) { log.push_back("b" + std::to_string(m.step)); });
  auto sub_a = a.create_subscription<msg::Action>("to_a", qos(), [&](const msg::Action& m) {
    log.push_back("a" + std::to_string(m.step) + " begins");
    to_b->publish(action(m.step));
    log.push_back("a" + std::to_string(m.step) + " ends");
  });
  auto to_a = b.create_publisher<msg::Action>("to_a", qos());
  // Outside the executor: queued until spin_some, never run inside publish.
  to_a->publish(action(1));
  EXPECT_TRUE(log.empty());
  ex->spin_some(std::chrono::milliseconds(100));
  EXPECT_EQ(log, (std::vector<std::string>{"a1 begins", "b1", "a1 ends"}));
}

TEST(IntraProcess, ABusySubscriberGetsTheSampleAfterItsCallbackInOrder) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip2", "a", ex), b(backend, "ip2", "b", ex);
  std::vector<std::string> log;
  int depth_a = 0, max_depth_a = 0;
  auto to_a = b.create_publisher<msg::Action>("to_a", qos());
  auto to_b = a.create_publisher<msg::Action>("to_b", qos());
  // a -> b -> a: b answers a while a's callback is still running (a is busy).
  auto sub_a = a.create_subscription<msg::Action>("to_a", qos(), [&](const msg::Action& m) {
    max_depth_a = std::max(max_depth_a, ++depth_a);
    log.push_back("a" + std::to_string(m.step));
    if (m.step < 4) to_b->publish(action(m.step + 1));
    --depth_a;
  });
  auto sub_b = b.create_subscription<msg::Action>("to_b", qos(), [&](const msg::Action& m) {
    log.push_back("b" + std::to_string(m.step));
    to_a->publish(action(m.step + 1));
  });
  to_a->publish(action(0));
  ex->spin_for(std::chrono::milliseconds(50));
  EXPECT_EQ(log, (std::vector<std::string>{"a0", "b1", "a2", "b3", "a4"}));
  EXPECT_EQ(max_depth_a, 1);  // never inside itself
}

TEST(IntraProcess, AnInPlaceSampleNeverOvertakesQueuedWork) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip3", "a", ex), b(backend, "ip3", "b", ex);
  std::vector<std::string> log;
  auto to_b = a.create_publisher<msg::Action>("to_b", qos());
  auto sub_b = b.create_subscription<msg::Action>("to_b", qos(), [&](const msg::Action& m) { log.push_back("b" + std::to_string(m.step)); });
  a.post([&] { to_b->publish(action(7)); });
  b.post([&] { log.push_back("b's posted work"); });  // queued on b before a runs
  ex->spin_for(std::chrono::milliseconds(50));
  // a runs first (lane order) and b is idle by then, but b's sample comes after b's earlier work.
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0], "b's posted work");
  EXPECT_EQ(log[1], "b7");
}

/// Strand a runs a job of `parts` parts, each posting the next to a (with
/// post_yielding or post) and some work to b, a strand of the same lane.
std::string interleaving(bool yielding, int parts) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip9", "a", ex), b(backend, "ip9", "b", ex);
  std::string log;
  std::function<void(int)> part = [&](int i) {
    log += "a" + std::to_string(i) + " ";
    b.post([&log, i] { log += "b" + std::to_string(i) + " "; });
    if (i + 1 == parts) return;
    if (yielding) a.post_yielding([&part, i] { part(i + 1); });
    else a.post([&part, i] { part(i + 1); });
  };
  a.post([&] { part(0); });
  ex->spin_for(std::chrono::milliseconds(50));
  return log;
}

TEST(IntraProcess, YieldingWorkLetsTheLanesOtherStrandsRunFirst) {
  // A plant's next trial (Node::post_yielding): b's work runs between a's parts.
  EXPECT_EQ(interleaving(true, 4), "a0 b0 a1 b1 a2 b2 a3 b3 ");
  // Posted plainly, a keeps the lane for its turn (up to 256 items) and b waits for all of it.
  EXPECT_EQ(interleaving(false, 4), "a0 a1 a2 a3 b0 b1 b2 b3 ");
}

TEST(IntraProcess, AThrowingCallbackFailsItsOwnStrandOnly) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip4", "a", ex), b(backend, "ip4", "b", ex);
  int after = 0, b_calls = 0;
  auto to_b = a.create_publisher<msg::Action>("to_b", qos());
  auto sub_b = b.create_subscription<msg::Action>("to_b", qos(), [&](const msg::Action&) {
    ++b_calls;
    throw std::runtime_error("b is broken");
  });
  a.post([&] {
    to_b->publish(action(1));  // in place: b throws inside this publish
    ++after;
    to_b->publish(action(2));  // b has failed: dropped
    ++after;
  });
  ex->spin_for(std::chrono::milliseconds(50));
  EXPECT_EQ(after, 2);
  EXPECT_EQ(b_calls, 1);
  EXPECT_EQ(a.failure(), "");
  EXPECT_EQ(b.failure(), "b is broken");
}

TEST(IntraProcess, LanesRunInParallelAndAStrandNeverRunsTwoCallbacksAtOnce) {
  // Two pipelines (lanes) ping-ponging in place, while a "vendor thread" hands
  // the first pipeline's nodes samples from outside: every sample arrives
  // exactly once and no node ever has two callbacks running.
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(2);
  constexpr int kRounds = 20000, kOutside = 2000;
  struct Pipeline {
    std::unique_ptr<Node> a, b;
    std::shared_ptr<Publisher<msg::Action>> to_a, to_b;
    std::shared_ptr<Subscription<msg::Action>> sa, sb;
    std::atomic<int> inside_a{0}, inside_b{0}, overlap{0}, got_a{0}, got_b{0}, outside{0};
  };
  std::vector<std::unique_ptr<Pipeline>> ps;
  for (int j = 0; j < 2; ++j) {
    auto p = std::make_unique<Pipeline>();
    const std::string ns = "ip5/p" + std::to_string(j);
    p->a = std::make_unique<Node>(backend, ns, "a", ex, true, j);
    p->b = std::make_unique<Node>(backend, ns, "b", ex, true, j);
    Pipeline* q = p.get();
    p->to_b = p->a->create_publisher<msg::Action>("to_b", qos());
    p->to_a = p->b->create_publisher<msg::Action>("to_a", qos());
    p->sa = p->a->create_subscription<msg::Action>("to_a", qos(), [q](const msg::Action& m) {
      if (q->inside_a.fetch_add(1) != 0) ++q->overlap;
      if (m.run_id == "outside") ++q->outside;
      else {
        ++q->got_a;
        if (m.step < kRounds) q->to_b->publish(action(m.step + 1));
      }
      q->inside_a.fetch_sub(1);
    });
    p->sb = p->b->create_subscription<msg::Action>("to_b", qos(), [q](const msg::Action& m) {
      if (q->inside_b.fetch_add(1) != 0) ++q->overlap;
      ++q->got_b;
      q->to_a->publish(action(m.step + 1));
      q->inside_b.fetch_sub(1);
    });
    ps.push_back(std::move(p));
  }
  for (auto& p : ps) {
    Pipeline* q = p.get();
    q->a->post([q] { q->to_b->publish(action(0)); });
  }
  std::thread vendor([&] {
    msg::Action a = action(0);
    a.run_id = "outside";
    for (int i = 0; i < kOutside; ++i) backend->arrive("rt/ip5/p0/to_a", a);
  });
  vendor.join();
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  // b gets steps 0, 2, .., kRounds and a 1, 3, .., kRounds + 1: kRounds + 2 samples a pipeline.
  const auto all_in = [&] {
    for (auto& p : ps)
      if (p->got_a + p->got_b < kRounds + 2) return false;
    return ps[0]->outside == kOutside;
  };
  while (std::chrono::steady_clock::now() < end && !all_in()) ex->spin_some(std::chrono::milliseconds(10));
  ex->shutdown();
  for (auto& p : ps) {
    EXPECT_EQ(p->overlap.load(), 0);
    EXPECT_EQ(p->got_a.load() + p->got_b.load(), kRounds + 2);
  }
  EXPECT_EQ(ps[0]->outside.load(), kOutside);
}

TEST(PooledSamples, ASampleIsReusedOnceNobodyHoldsItAndClearedFirst) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip6", "a", ex), b(backend, "ip6", "b", ex);
  StepInbox<msg::Responsibility> held;
  bool hold = false;
  auto sub = b.create_shared_subscription<msg::Responsibility>(
      "r", qos(), [&](const msg::Responsibility& m, const std::shared_ptr<const void>& owner) {
        if (hold) held.put(m.step, m, owner);
      });
  Replayable<msg::Responsibility> out(a.create_publisher<msg::Responsibility>("r", qos()));
  const msg::Responsibility* first = nullptr;
  const msg::Responsibility* second = nullptr;
  a.post([&] {
    msg::Responsibility& r = out.next();
    first = &r;
    r.run_id = "run 1";
    r.step = 1;
    r.layer = "rl";
    r.module_ids = {"A", "B"};
    r.responsibility = {0.25, 0.75};
    out.publish_next();
    // Nobody kept step 1: step 2 is filled in the same storage, emptied first
    // but for the run id, layer and module ids, which a publisher sends every
    // step (empty_for_next; it sets them with stamp and assign_if_changed).
    msg::Responsibility& r2 = out.next();
    EXPECT_EQ(&r2, first);
    EXPECT_EQ(r2.run_id, "run 1");
    EXPECT_EQ(r2.layer, "rl");
    EXPECT_EQ(r2.module_ids, (std::vector<std::string>{"A", "B"}));
    msg::Responsibility rest = r2;
    rest.run_id.clear();
    rest.layer.clear();
    rest.module_ids.clear();
    EXPECT_EQ(rest, msg::Responsibility{});
    EXPECT_GE(r2.responsibility.capacity(), 2u);
    r2.step = 2;
    hold = true;
    out.publish_next();  // b keeps step 2
    second = &out.next();
  });
  ex->spin_for(std::chrono::milliseconds(50));
  EXPECT_NE(second, first);  // step 2 is still held: a fresh sample
  ASSERT_NE(held.find(2), nullptr);
  EXPECT_EQ(held.find(2)->step, 2u);
  EXPECT_EQ(held.find(2), first);  // held by sharing, not copied
  held.drop_through(2);
  EXPECT_TRUE(held.empty());
}

TEST(PooledSamples, AStepInboxKeepsStepOrderAndReplacesARepeat) {
  StepInbox<msg::Action> in;
  std::vector<std::shared_ptr<msg::Action>> samples;
  for (uint64_t k : {5, 3, 4, 4}) {
    samples.push_back(std::make_shared<msg::Action>(action(k)));
    in.put(k, *samples.back(), samples.back());
  }
  EXPECT_EQ(in.first_step(), 3u);
  EXPECT_EQ(in.find(4), samples[3].get());  // the repeat replaced the first Action(4)
  EXPECT_EQ(samples[2].use_count(), 1);     // and let go of it
  in.drop_through(4);
  EXPECT_EQ(in.first_step(), 5u);
  EXPECT_EQ(in.find(3), nullptr);
}

TEST(StrandQueue, KeepsArrivalOrderAcrossGrowthAndWrapAndLetsGoOfWhatItPopped) {
  detail::FifoRing<std::shared_ptr<int>> q;
  std::vector<std::shared_ptr<int>> items;
  for (int i = 0; i < 40; ++i) items.push_back(std::make_shared<int>(i));
  // Push and pop out of step, so the ring wraps and grows with items queued.
  int pushed = 0, popped = 0;
  for (int round = 0; round < 10; ++round) {
    for (int j = 0; j < 3 + round % 4 && pushed < 40; ++j) q.push_back(std::shared_ptr<int>(items[pushed++]));
    for (int j = 0; j < 2 && !q.empty(); ++j) {
      const std::shared_ptr<int> v = q.pop_front();
      EXPECT_EQ(*v, popped);
      EXPECT_EQ(items[popped].use_count(), 2) << "the ring still holds item " << popped;  // items and v
      ++popped;
    }
  }
  while (!q.empty()) EXPECT_EQ(*q.pop_front(), popped++);
  EXPECT_EQ(popped, pushed);
  for (const auto& p : items) EXPECT_EQ(p.use_count(), 1);
}

TEST(IntraProcess, ASampleGoesThroughDdsOnlyWhileAReaderInAnotherParticipantIsMatched) {
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip7", "a", ex), b(backend, "ip7", "b", ex);
  int got = 0;
  auto pub = a.create_publisher<msg::Action>("to_b", qos());
  auto sub = b.create_subscription<msg::Action>("to_b", qos(), [&](const msg::Action&) { ++got; });
  ASSERT_EQ(backend->writers.size(), 1u);
  NoWireBackend::Writer& w = *backend->writers[0];
  pub->publish(action(1));  // the in-process reader only
  w.remote = 1;             // the vendor's listener: a reader in another participant matched
  pub->publish(action(2));
  pub->publish(action(3));
  w.remote = 0;  // and gone again
  pub->publish(action(4));
  ex->spin_some(std::chrono::milliseconds(100));
  EXPECT_EQ(w.writes, 2) << "DDS carries a sample only while a remote reader is matched";
  EXPECT_EQ(got, 4) << "the in-process reader gets every sample either way";
  EXPECT_EQ(pub->matched_readers(), 1);
}

TEST(IntraProcess, AMatchingSubscriptionCountsAsAReaderButTakesNoSample) {
  // A fused step's forward, rl and arbiter components read State this way
  // (framework/fused_step.hpp): the plant sees four readers, one of them takes samples.
  auto backend = std::make_shared<NoWireBackend>();
  auto ex = std::make_shared<Executor>(1);
  Node a(backend, "ip8", "a", ex), b(backend, "ip8", "b", ex);
  auto pub = a.create_publisher<msg::Action>("to_b", qos());
  EXPECT_FALSE(pub->has_readers());
  auto matching = b.create_matching_subscription<msg::Action>("to_b", qos());
  EXPECT_EQ(pub->matched_readers(), 1) << "a writer counts the matching reader";
  EXPECT_EQ(matching->matched_writers(), 1) << "and the matching reader counts the writer";
  EXPECT_FALSE(pub->has_readers()) << "but no sample of it would reach anyone";
  pub->publish(action(1));
  ex->spin_some(std::chrono::milliseconds(50));
  ASSERT_EQ(backend->writers.size(), 1u);
  NoWireBackend::Writer& w = *backend->writers[0];
  EXPECT_EQ(w.writes, 0) << "nor DDS: no remote reader";
  backend->arrive("rt/ip8/to_b", action(2));  // a sample from another participant is taken and dropped
  ex->spin_some(std::chrono::milliseconds(50));
  int got = 0;
  auto taking = b.create_subscription<msg::Action>("to_b", qos(), [&](const msg::Action&) { ++got; });
  EXPECT_EQ(pub->matched_readers(), 2);
  EXPECT_TRUE(pub->has_readers()) << "a subscription that takes samples";
  pub->publish(action(3));
  ex->spin_some(std::chrono::milliseconds(50));
  EXPECT_EQ(got, 1) << "the taking subscription gets each sample once, the matching one none";
  taking.reset();
  EXPECT_FALSE(pub->has_readers());
  w.remote = 1;  // a reader in another participant (a live monitor) matched
  EXPECT_TRUE(pub->has_readers()) << "a remote reader wants the samples";
}

TEST(PooledSamples, EveryMessageKeepsItsRunIdAndStampSetsAnother) {
  msg::Action a = action(7);
  a.run_id = "a run id longer than sixteen characters";
  const char* storage = a.run_id.data();
  empty_for_next(a);
  EXPECT_EQ(a.run_id, "a run id longer than sixteen characters");
  EXPECT_EQ(a.run_id.data(), storage);  // kept, not rebuilt
  EXPECT_EQ(a.step, 0u);
  EXPECT_TRUE(a.u.empty());
  msg::State s;
  s.run_id = "another run";
  s.step = 9;
  stamp(a, s);
  EXPECT_EQ(a.run_id, "another run");
  EXPECT_EQ(a.step, 9u);
}

TEST(SameText, AgreesWithStringEqualityAtEveryLengthAndPlaceOfADifference) {
  // Lengths around the 8-byte chunks, a difference at every position (in a
  // chunk and in the tail), and equal lengths against unequal ones.
  for (size_t n = 0; n <= 26; ++n) {
    std::string a(n, 'x');
    for (size_t i = 0; i < n; ++i) a[i] = static_cast<char>('a' + (i * 7) % 26);
    EXPECT_TRUE(same_text(a, std::string(a))) << n;
    EXPECT_FALSE(same_text(a, a + "y")) << n;
    EXPECT_FALSE(same_text(a + "y", a)) << n;
    for (size_t i = 0; i < n; ++i) {
      std::string b = a;
      b[i] = static_cast<char>(b[i] ^ 0x20);
      EXPECT_FALSE(same_text(a, b)) << n << " " << i;
      EXPECT_EQ(same_text(a, b), a == b);
    }
  }
  EXPECT_TRUE(same_texts({"r1", "r2"}, {"r1", "r2"}));
  EXPECT_FALSE(same_texts({"r1", "r2"}, {"r1", "r3"}));
  EXPECT_FALSE(same_texts({"r1", "r2"}, {"r1"}));
  std::vector<std::string> ids{"f1"};
  assign_if_changed(ids, std::vector<std::string>{"f1", "f2"});
  EXPECT_EQ(ids, (std::vector<std::string>{"f1", "f2"}));
}
