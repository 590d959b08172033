// A learner's input journal (components/framework/journal.hpp) as a rejoin
// reads it back from disk: the input is a journal segment's records (the
// target writes the segment's first line itself, so the fuzzer works on the
// records). The replay must give records to the takers or throw a
// CheckpointError naming the file; every message it gives must encode back
// to the bytes it came from (decode_message took exactly one message).
// Anything else (another exception, a crash, an allocation over
// -rss_limit_mb) is a finding.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <tuple>

#include "framework/checkpoints.hpp"
#include "framework/journal.hpp"
#include "mosaic/msg/all.hpp"
#include "yaml_input.hpp"

namespace {

using Messages = std::tuple<mosaic::msg::Action, mosaic::msg::ForwardPrediction, mosaic::msg::Responsibility, mosaic::msg::RewardEstimate,
                            mosaic::msg::RlCandidates, mosaic::msg::State, mosaic::msg::TrialSummary, mosaic::msg::WalkerSample,
                            mosaic::msg::WalkerTrial>;

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "mosaic fuzz: FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

template <class M>
void take(const M& m) {
  std::string bytes;
  mosaic::encode_message(m, bytes);
  M back;
  if (!mosaic::decode_message(bytes, back) || !(back == m)) finding(std::string(M::kName) + " does not round-trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const mosaic::fuzz::InputFolder folder;
  mosaic::RunParameters run;
  run.config = std::string(MOSAIC_SOURCE_DIR) + "/launch_scripts/pendulum.yaml";
  run.checkpoint_dir = folder.dir().string();
  run.journal = true;
  const mosaic::ComponentCheckpoints ckpt("rl", "pendulum", run);
  // The segment: its first line as the journal writes it, then the input.
  {
    mosaic::InputJournal writer;
    writer.open(ckpt, true);
    writer.begin({});
  }
  const std::string path = mosaic::component_journal_path(ckpt.dir(), "rl", {});
  std::FILE* f = std::fopen(path.c_str(), "ab");
  if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) finding("cannot write " + path);
  mosaic::InputJournal journal;
  std::apply([&](auto... m) { (journal.topic<decltype(m)>([](const decltype(m)& x, const mosaic::InputJournal::Owner&) { take(x); }), ...); },
             Messages{});
  journal.open(ckpt, true);
  try {
    journal.replay({});
  } catch (const mosaic::CheckpointError& e) {
    if (std::string(e.what()).find(path) == std::string::npos) finding(std::string("an error without the file's name: ") + e.what());
  } catch (const std::exception& e) {
    finding(std::string("not a CheckpointError: ") + e.what());
  }
  return 0;
}
