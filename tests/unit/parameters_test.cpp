// Component parameters (components/framework/parameters.hpp): declared with a
// default and a check, unknown keys refused naming the known ones, and the
// container's run options arriving as overrides of the run-wide parameters.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "framework/lockstep.hpp"
#include "framework/parameters.hpp"

using namespace mosaic;

namespace {

ComponentContext context(const std::string& yaml) { return {"plant", YAML::Load(yaml), "run.yaml"}; }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Parameters, DeclaredKeysGiveTheirValueOrTheDefault) {
  Parameters p(context("{action_deadline: 2.5, state_readers: 1}"));
  EXPECT_DOUBLE_EQ(p.number("action_deadline", 5.0), 2.5);
  EXPECT_EQ(p.integer("state_readers", 4), 1);
  EXPECT_EQ(p.string("run_id", "run"), "run");
  EXPECT_TRUE(p.boolean("quick", true));
  EXPECT_NO_THROW(p.finish());
}

TEST(Parameters, ABadValueOrAnUnknownKeyIsNamedInOneLine) {
  std::string e = error_of([] {
    Parameters p(context("{action_deadline: -1}"));
    p.number("action_deadline", 5.0, [](double v) { return v > 0 ? "" : "must be > 0 [s]"; });
  });
  EXPECT_EQ(e, "run.yaml: component 'plant': action_deadline: must be > 0 [s]");
  e = error_of([] {
    Parameters p(context("{state_readers: many}"));
    p.integer("state_readers", 4);
  });
  EXPECT_EQ(e, "run.yaml: component 'plant': state_readers: expected a whole number, got 'many'");
  e = error_of([] {
    Parameters p(context("{action_deadlin: 2}"));
    p.number("action_deadline", 5.0);
    p.integer("state_readers", 4);
    p.finish();
  });
  EXPECT_EQ(e, "run.yaml: component 'plant': unknown parameter 'action_deadlin' (known: action_deadline, state_readers)");
  e = error_of([] { Parameters p(context("[1, 2]")); });
  EXPECT_EQ(e, "run.yaml: component 'plant': its parameters must be a map");
}

TEST(Parameters, TheContainersOptionsOverrideTheLaunchFilesRunParameters) {
  RunParameters cli;
  cli.config = "/x/pendulum.yaml";
  cli.seeds = 3;
  cli.quick = true;
  cli.out_dir = "/tmp/out";
  cli.tau = 0.5;
  cli.pipelines = 2;
  cli.pipeline = 1;
  cli.observers = 2;
  YAML::Node params = YAML::Load("{config: other.yaml, seeds: 10, run_id: pendulum}");
  for (const auto& kv : run_parameter_overrides(cli, true, true)) params[kv.first.as<std::string>()] = kv.second;
  Parameters p({"rl", params, "run.yaml"});
  const RunParameters r = declare_run_parameters(p);
  p.finish();
  EXPECT_EQ(r.config, "/x/pendulum.yaml");
  EXPECT_EQ(r.seeds, 3);
  EXPECT_EQ(r.first_seed, -1) << "not given: the experiment file's";
  EXPECT_TRUE(r.quick);
  EXPECT_EQ(r.out_dir, "/tmp/out");
  EXPECT_DOUBLE_EQ(r.tau, 0.5);
  EXPECT_EQ(r.pipelines, 2);
  EXPECT_EQ(r.pipeline, 1);
  EXPECT_EQ(r.observers, 2);
  EXPECT_EQ(r.run_id, "pendulum") << "a launch-file value no option overrides stays";
  const std::string e = error_of([] {
    Parameters q(context("{seeds: 0}"));
    declare_run_parameters(q);
  });
  EXPECT_NE(e.find("config: the experiment YAML is required"), std::string::npos) << e;
  EXPECT_EQ(error_of([] {
              Parameters q(context("{config: a.yaml, seeds: 0}"));
              declare_run_parameters(q);
            }),
            "run.yaml: component 'plant': seeds: must be >= 1");
}

TEST(LockstepInput, AStateThatDoesNotFitTheRunIsNamed) {
  // A message from another process is input: its run, sizes and values are
  // checked before it touches a bank (components/framework/lockstep.hpp).
  msg::State s;
  s.run_id = "pendulum";
  s.x = {0.1, 0.2};
  s.trial_start = true;
  EXPECT_EQ(state_misfit(s, "pendulum", 2, 1), "");
  EXPECT_EQ(state_misfit(s, "other", 2, 1), "run_id 'pendulum' is not this run's ('other')");
  EXPECT_EQ(state_misfit(s, "pendulum", 4, 1), "x has 2 entries, expected 4");
  s.trial_start = false;
  s.x_prev = {0.0, 0.0};
  s.u_prev = {};
  EXPECT_EQ(state_misfit(s, "pendulum", 2, 1), "u_prev has 0 entries, expected 1");
  s.u_prev = {1e308 * 10};
  EXPECT_EQ(state_misfit(s, "pendulum", 2, 1), "u_prev is not finite");
  s.u_prev = {1.0};
  s.r_prev = std::nan("");
  EXPECT_EQ(state_misfit(s, "pendulum", 2, 1), "r_prev is not finite");
  DropCounter drops("rl");
  EXPECT_EQ(drops.status(), "");
  for (int i = 0; i < 12; ++i) drops.drop("state", static_cast<uint64_t>(i), "test");
  EXPECT_EQ(drops.count(), 12u);
  EXPECT_EQ(drops.status(), "dropped 12 messages that did not fit the run");
}

TEST(LockstepInput, EachCheckRefusesEveryKindOfMisfitItsFastPathLooksAt) {
  // The checks answer a fitting message without building a reason (a fast
  // path of booleans); each field the fast path reads must still refuse.
  msg::State s;
  s.run_id = "run";
  s.x = {0.1, 0.2};
  s.x_prev = {0.0, 0.0};
  s.u_prev = {1.0};
  s.r_prev = 0.5;
  EXPECT_EQ(state_misfit(s, "run", 2, 1), "");
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  auto with = [&](auto change) {
    msg::State t = s;
    change(t);
    return state_misfit(t, "run", 2, 1);
  };
  EXPECT_EQ(with([&](msg::State& t) { t.x = {0.1}; }), "x has 1 entries, expected 2");
  EXPECT_EQ(with([&](msg::State& t) { t.x[1] = nan; }), "x is not finite");
  EXPECT_EQ(with([&](msg::State& t) { t.x_prev = {0.0, 0.0, 0.0}; }), "x_prev has 3 entries, expected 2");
  EXPECT_EQ(with([&](msg::State& t) { t.x_prev[0] = -inf; }), "x_prev is not finite");
  EXPECT_EQ(with([&](msg::State& t) { t.u_prev[0] = inf; }), "u_prev is not finite");
  EXPECT_EQ(with([&](msg::State& t) { t.r_prev = nan; }), "r_prev is not finite");
  // A trial's first state has no transition: its x_prev, u_prev and r_prev are not read.
  EXPECT_EQ(with([&](msg::State& t) { t.trial_start = true; t.x_prev.clear(); t.u_prev.clear(); t.r_prev = nan; }), "");
  EXPECT_EQ(with([&](msg::State& t) { t.trial_start = true; t.x[0] = nan; }), "x is not finite");

  msg::Responsibility r;
  r.run_id = "run";
  r.responsibility = {0.25, 0.75};
  EXPECT_EQ(responsibility_misfit(r, "run", 2), "");
  EXPECT_EQ(responsibility_misfit(r, "other", 2), "another run's");
  EXPECT_EQ(responsibility_misfit(r, "run", 3), "responsibility has 2 entries, expected 3");
  r.responsibility[1] = nan;
  EXPECT_EQ(responsibility_misfit(r, "run", 2), "responsibility is not finite");

  msg::Action a;
  a.run_id = "run";
  a.u = {0.3};
  EXPECT_EQ(action_misfit(a, "run", 1), "");
  EXPECT_EQ(action_misfit(a, "other", 1), "another run's");
  EXPECT_EQ(action_misfit(a, "run", 2), "u has 1 entries, expected 2");
  a.u[0] = inf;
  EXPECT_EQ(action_misfit(a, "run", 1), "u is not finite");

  // The window [first, first + kLockstepWindow), without overflow at the top of the range.
  DropCounter drops("test");
  EXPECT_FALSE(drops.admit("t", 9, 10, ""));
  EXPECT_TRUE(drops.admit("t", 10, 10, ""));
  EXPECT_TRUE(drops.admit("t", 10 + kLockstepWindow - 1, 10, ""));
  EXPECT_FALSE(drops.admit("t", 10 + kLockstepWindow, 10, ""));
  EXPECT_FALSE(drops.admit("t", 10, 10, "a reason"));
  const uint64_t top = std::numeric_limits<uint64_t>::max();
  EXPECT_TRUE(drops.admit("t", top, top - 1, ""));
  EXPECT_FALSE(drops.admit("t", 3, top - 1, ""));
  EXPECT_EQ(drops.count(), 4u);
}

TEST(LockstepRecovery, AStepDeadlineResendsAfterEachMissAndFailsAfterKInARow) {
  using clock = std::chrono::steady_clock;
  StepDeadline d(2.0, 3);  // 2 s per wait, the run fails at the third miss in a row
  const clock::time_point t0{};
  d.begin(t0);
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(1999)), StepDeadline::Verdict::wait);
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(2001)), StepDeadline::Verdict::resend);  // miss 1; the wait starts again
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(4000)), StepDeadline::Verdict::wait);
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(4002)), StepDeadline::Verdict::resend);  // miss 2
  d.begin(t0 + std::chrono::seconds(5));  // the step completed: a new one is waited for, the row starts over
  EXPECT_EQ(d.in_a_row(), 0);
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(7001)), StepDeadline::Verdict::resend);
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(9002)), StepDeadline::Verdict::resend);
  EXPECT_EQ(d.check(t0 + std::chrono::milliseconds(11003)), StepDeadline::Verdict::fail);
  EXPECT_EQ(d.misses(), 5);
  EXPECT_EQ(d.describe(17, "action"), "step 17: action missed the 2 s deadline (3 in a row of at most 3, 5 misses)");
}

TEST(LockstepRecovery, TheDeadlineParametersAreCheckedAndDefaultToAMinute) {
  const auto context = [](const std::string& yaml) { return ComponentContext{"plant", YAML::Load(yaml), "run.yaml"}; };
  {
    Parameters p(context("{}"));
    const StepDeadline d = declare_step_deadline(p);
    EXPECT_EQ(d.seconds() * d.limit(), 60.0);
  }
  std::string e;
  try {
    Parameters p(context("{deadline_misses_to_fail: 0}"));
    declare_step_deadline(p);
  } catch (const std::runtime_error& x) {
    e = x.what();
  }
  EXPECT_EQ(e, "run.yaml: component 'plant': deadline_misses_to_fail: must be in [1, 1000000]");
}

TEST(LockstepRecovery, ASecondDifferentAnswerForAStepIsAConflictAndAReplayIsNot) {
  AnswerCheck answers;
  msg::Action first, replay, other;
  first.step = replay.step = other.step = 7;
  first.u = replay.u = {0.5};
  other.u = {10.0};
  EXPECT_EQ(answers.check(first, nullptr), "");       // nothing held, nothing used: the first answer
  EXPECT_EQ(answers.check(replay, &first), "");       // held, equal: a replay
  EXPECT_NE(answers.check(other, &first), "");        // held, different
  answers.used(first);
  EXPECT_EQ(answers.check(replay, nullptr), "");      // late replay of the step taken
  EXPECT_NE(answers.check(other, nullptr).find("two different Action(7) with this run's id"), std::string::npos);
  other.step = 8;
  EXPECT_EQ(answers.check(other, nullptr), "");       // another step: nothing to compare with
}
