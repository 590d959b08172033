// The input journal of a learner restarted in place (restart: rejoin;
// components/framework/journal.hpp): messages round-trip field by field,
// replay gives exactly the committed inputs in the order they were used,
// across segments, a record cut short by a kill is cut off, and anything
// else that does not read is one error naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../support/scratch.hpp"
#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "mosaic/msg/all.hpp"

namespace fs = std::filesystem;
using namespace mosaic;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = mosaic::test::scratch(fs::temp_directory_path() / ("mosaic-journal-test-" + std::to_string(::getpid()))) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

RunParameters run_in(const fs::path& dir) {
  RunParameters r;
  r.config = std::string(MOSAIC_SOURCE_DIR) + "/launch_scripts/pendulum.yaml";  // part of the content key
  r.checkpoint_dir = dir.string();
  r.checkpoint_every = 1;
  r.journal = true;
  return r;
}

msg::State state(uint64_t step) {
  msg::State s;
  s.run_id = "run-1";
  s.step = step;
  s.sim_time = 0.02 * static_cast<double>(step);
  s.seed = 3;
  s.block = 2;
  s.trial_start = step % 2 == 0;
  s.terminal_reason = step == 4 ? "over_rotation" : "";
  s.x = {0.1 * static_cast<double>(step), -1.5};
  s.u_prev = {0.25};
  s.r_prev = -0.5;
  return s;
}

/// A journal as a learner has it: two topics, their takers appending what they get.
struct Learner {
  InputJournal journal;
  std::vector<std::string> got;  // "state <step>" / "resp <step>"
  int state_tag = 0, resp_tag = 0;
  Learner(const ComponentCheckpoints& ckpt) {
    state_tag = journal.topic<msg::State>([this](const msg::State& s, const InputJournal::Owner&) {
      EXPECT_EQ(s, state(s.step));
      got.push_back("state " + std::to_string(s.step));
    });
    resp_tag = journal.topic<msg::Responsibility>([this](const msg::Responsibility& r, const InputJournal::Owner&) {
      got.push_back("resp " + std::to_string(r.step));
    });
    journal.open(ckpt, true);
  }
};

msg::Responsibility resp(uint64_t step) {
  msg::Responsibility r;
  r.run_id = "run-1";
  r.step = step;
  r.layer = "rl";
  r.module_ids = {"A", "B"};
  r.responsibility = {0.25, 0.75};
  return r;
}

}  // namespace

TEST(Journal, MessagesRoundTripFieldByField) {
  for (const msg::State& s : {state(0), state(4), msg::State{}}) {
    std::string bytes;
    encode_message(s, bytes);
    msg::State back;
    ASSERT_TRUE(decode_message(bytes, back));
    EXPECT_EQ(back, s);
  }
  msg::Responsibility r = resp(7);
  r.module_ids = {"", "r_I", std::string(300, 'x')};
  std::string bytes;
  encode_message(r, bytes);
  msg::Responsibility back;
  ASSERT_TRUE(decode_message(bytes, back));
  EXPECT_EQ(back, r);
}

TEST(Journal, ADecoderRefusesWhatIsNotExactlyOneMessage) {
  std::string bytes;
  encode_message(state(3), bytes);
  msg::State s;
  EXPECT_FALSE(decode_message(std::string_view(bytes).substr(0, bytes.size() - 1), s));  // short
  EXPECT_FALSE(decode_message(bytes + "x", s));                                          // bytes left over
  // run_id's count says 2^31 entries: refused before anything is allocated.
  std::string huge = bytes;
  const uint32_t n = 1u << 31;
  std::memcpy(huge.data(), &n, sizeof n);
  EXPECT_FALSE(decode_message(huge, s));
  // trial_start (after run_id, step, sim_time, seed, block, trial, trial_step) is 2: not a boolean.
  std::string bad_bool = bytes;
  const size_t at = sizeof(uint32_t) + state(3).run_id.size() + 8 + 8 + 4 * 4;
  bad_bool[at] = 2;
  EXPECT_FALSE(decode_message(bad_bool, s));
}

TEST(Journal, ReplayGivesTheCommittedInputsInTheOrderOfUseAcrossSegments) {
  const fs::path dir = fresh_dir("order");
  const ComponentCheckpoints ckpt("rl", "pendulum", run_in(dir));
  {
    Learner l(ckpt);
    l.journal.begin({});  // the run's start
    l.journal.used(l.state_tag, state(0));
    l.journal.used(l.resp_tag, resp(0));
    l.journal.used(l.state_tag, state(1));
    l.journal.commit();
    l.journal.used(l.resp_tag, resp(1));  // used before the cut: its segment is the one before
    l.journal.begin({3, 1});              // a checkpoint after seed 3, block 1
    l.journal.used(l.state_tag, state(2));
    l.journal.commit();
    l.journal.used(l.resp_tag, resp(2));  // never committed: fed no output, so not on disk
  }
  EXPECT_TRUE(fs::exists(component_journal_path(dir.string(), "rl", {})));
  EXPECT_TRUE(fs::exists(component_journal_path(dir.string(), "rl", {3, 1})));
  {
    Learner from_start(ckpt);
    EXPECT_EQ(from_start.journal.replay({}), 5);
    EXPECT_EQ(from_start.got, (std::vector<std::string>{"state 0", "resp 0", "state 1", "resp 1", "state 2"}));
  }
  Learner from_cut(ckpt);
  EXPECT_EQ(from_cut.journal.replay({3, 1}), 1);
  EXPECT_EQ(from_cut.got, (std::vector<std::string>{"state 2"}));
  // It journals on at the end of the last segment.
  from_cut.journal.used(from_cut.state_tag, state(3));
  from_cut.journal.commit();
  Learner again(ckpt);
  EXPECT_EQ(again.journal.replay({3, 1}), 2);
  EXPECT_EQ(again.got, (std::vector<std::string>{"state 2", "state 3"}));
}

TEST(Journal, ARecordCutShortByAKillIsCutOffAndOtherDamageNamesTheFile) {
  const fs::path dir = fresh_dir("torn");
  const ComponentCheckpoints ckpt("arbiter", "pendulum", run_in(dir));
  {
    Learner l(ckpt);
    l.journal.begin({});
    for (uint64_t k = 0; k < 3; ++k) l.journal.used(l.state_tag, state(k));
    l.journal.commit();
  }
  const std::string path = component_journal_path(dir.string(), "arbiter", {});
  const auto whole = fs::file_size(path);
  {
    std::ofstream(path, std::ios::app | std::ios::binary) << std::string("\x40\0\0\0\1\2", 6);  // a record's head, cut short
  }
  {
    Learner l(ckpt);
    EXPECT_EQ(l.journal.replay({}), 3);
  }
  EXPECT_EQ(fs::file_size(path), whole) << "the torn record stays";
  // A damaged record that is not the last one: an error naming the file, nothing replayed past it.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(whole) - 3);
    f.put('\x7f');
  }
  {
    Learner l(ckpt);
    l.journal.begin({0, 1});  // a later segment: the damaged one is no longer the last
  }
  Learner l(ckpt);
  try {
    l.journal.replay({});
    FAIL() << "a damaged journal replayed";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": record 3 at byte"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is damaged"), std::string::npos) << e.what();
  }
}

TEST(Journal, AnotherComponentsOrAnotherRunsJournalIsRefused) {
  const fs::path dir = fresh_dir("other");
  {
    const ComponentCheckpoints ckpt("rl", "pendulum", run_in(dir));
    Learner l(ckpt);
    l.journal.begin({});
  }
  RunParameters other_run = run_in(dir);
  other_run.seeds = 7;  // another content key
  const ComponentCheckpoints ckpt("rl", "pendulum", other_run);
  Learner l(ckpt);
  try {
    l.journal.replay({});
    FAIL() << "another run's journal was replayed";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("not this component's journal of this run"), std::string::npos) << e.what();
  }
  // No segment for the checkpoint it would rejoin from: named, not a silent fresh start.
  try {
    l.journal.replay({0, 2});
    FAIL() << "a rejoin without its journal went on";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(component_journal_path(dir.string(), "rl", {0, 2}) + ": missing"), std::string::npos) << e.what();
  }
}

TEST(Journal, OffItWritesNothing) {
  const fs::path dir = fresh_dir("off");
  RunParameters r = run_in(dir);
  r.journal = false;
  const ComponentCheckpoints ckpt("rl", "pendulum", r);
  InputJournal j;
  j.open(ckpt, ckpt.journaling());
  EXPECT_FALSE(j.on());
  j.begin({});
  j.used(0, state(0));
  j.commit();
  EXPECT_TRUE(fs::is_empty(dir));
}
