// A recording from another machine may be damaged anywhere. The log reader bounds every
// length by the bytes present, skips what is damaged (reporting where) and keeps the rest:
// no gigabyte allocation from a 100-byte event, no exception that stops the analysis, no
// overflowing arithmetic on a corrupt sequence number.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"
#include "hybridsim/run_t.hpp"
#include "cli_runner.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"

namespace {

using namespace hybridsim;

void put_be(std::string& out, std::uint64_t v, int bytes) {
  for (int k = bytes - 1; k >= 0; --k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
}

/// One LCM log event (the lcm-logger file format) carrying `data` on `channel`.
std::string event(std::int64_t number, const std::string& channel, const std::string& data) {
  std::string e;
  put_be(e, 0xEDA1DA01u, 4);
  put_be(e, static_cast<std::uint64_t>(number), 8);
  put_be(e, 0, 8);  // timestamp
  put_be(e, channel.size(), 4);
  put_be(e, data.size(), 4);
  return e + channel + data;
}

template <class M>
std::string encoded(const M& m) {
  std::string s(static_cast<std::size_t>(m.getEncodedSize()), '\0');
  m.encode(s.data(), 0, static_cast<int>(s.size()));
  return s;
}

frame_t frame(std::int64_t seq) {
  frame_t m{};
  m.seq = seq;
  m.frame = seq;
  m.t = 0.01 * static_cast<double>(seq);
  m.computed = true;
  m.nstates = 1;
  m.state = {1.0};
  m.nchannels = 1;
  m.raw = m.adc = m.updated = {0.5};
  m.nfunctions = 1;
  m.function_value = m.dac = {0.25};
  return m;
}

frame_batch_t batch(std::int64_t first_seq, int count) {
  frame_batch_t b{};
  b.count = count;
  b.nstates = b.nchannels = b.nfunctions = 1;
  for (int i = 0; i < count; ++i) {
    b.seq.push_back(first_seq + i);
    b.frame.push_back(first_seq + i);
    b.t.push_back(0.01 * static_cast<double>(first_seq + i));
    b.wall_time_ns.push_back(0);
    b.wake_latency_us.push_back(0);
    b.compute_us.push_back(0);
    b.overrun.push_back(false);
    b.computed.push_back(true);
    b.state.push_back({1.0});
    b.raw.push_back({0.5});
    b.adc.push_back({0.5});
    b.updated.push_back({0.5});
    b.function_value.push_back({0.25});
    b.dac.push_back({0.25});
  }
  return b;
}

/// Overwrites the big-endian int32 at byte `at` of an encoded message.
std::string with_be32(std::string data, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) data[at + k] = static_cast<char>((v >> (8 * (3 - k))) & 0xFF);
  return data;
}

constexpr std::size_t kBatchCount = 8 + 8;  // fingerprint, batch_seq

bool has_problem(const LcmLog& log, const std::string& text) {
  for (const auto& p : log.problems)
    if (p.what.find(text) != std::string::npos) return true;
  return false;
}

TEST(LcmLogDamage, AHugeBatchCountInATinyEventIsSkippedWithoutAllocatingIt) {
  // Under an address-space limit of 8 GiB, believing 0x7fffffff frames (16 GiB per array)
  // throws bad_alloc. Sanitizers reserve terabytes of shadow memory, so there the limit is
  // left off and the test checks only that the event is skipped.
  const std::string bad = with_be32(encoded(batch(2, 1)), kBatchCount, 0x7fffffffu);
  ASSERT_LT(bad.size(), 200u);
  const std::string log_bytes = event(0, "HYBRIDSIM_FRAMES", encoded(batch(0, 2))) +
                                event(1, "HYBRIDSIM_FRAMES", bad) +
                                event(2, "HYBRIDSIM_FRAMES", encoded(batch(3, 2)));
  rlimit old{};
  getrlimit(RLIMIT_AS, &old);
  rlimit tight = old;
  tight.rlim_cur = std::min<rlim_t>(old.rlim_max, rlim_t{8} << 30);  // far below 7.7 GB of frames
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  setrlimit(RLIMIT_AS, &tight);
#endif
  LcmLog log;
  bool threw = false;
  try {
    log = parse_lcm_log(log_bytes, "damaged.lcmlog");
  } catch (...) {
    threw = true;
  }
  setrlimit(RLIMIT_AS, &old);
  ASSERT_FALSE(threw);
  EXPECT_TRUE(has_problem(log, "event 1 on HYBRIDSIM_FRAMES does not decode as hybridsim.frame_batch_t"))
      << log.problems.size();
  EXPECT_EQ(log.frames.size(), 4u);  // the events around it are kept
  EXPECT_EQ(log.missing, 1);         // seq 2 was in the damaged event
}

TEST(LcmLogDamage, ANegativeBatchCountSkipsThatEventAndTheAnalysisGoesOn) {
  const std::string bad = with_be32(encoded(batch(2, 1)), kBatchCount, 0xfffffff0u);
  const std::string log_bytes =
      event(0, "HYBRIDSIM_FRAMES", encoded(batch(0, 2))) + event(1, "HYBRIDSIM_FRAMES", bad);
  LcmLog log;
  ASSERT_NO_THROW(log = parse_lcm_log(log_bytes, "negative.lcmlog"));
  EXPECT_TRUE(has_problem(log, "event 1 on HYBRIDSIM_FRAMES does not decode"));
  EXPECT_EQ(log.frames.size(), 2u);
  EXPECT_NO_THROW(analyze_lcm_log(log));
}

TEST(LcmLogDamage, ANegativeArraySizeInAFrameIsSkipped) {
  std::string bad = encoded(frame(1));
  const std::size_t nstates_at = 8 + 6 * 8 + 2;
  bad[nstates_at] = '\xff';  // nstates = -1 (0xff01)
  const std::string log_bytes = event(0, "HYBRIDSIM_FRAME", encoded(frame(0))) +
                                event(1, "HYBRIDSIM_FRAME", bad) +
                                event(2, "HYBRIDSIM_FRAME", encoded(frame(2)));
  LcmLog log;
  ASSERT_NO_THROW(log = parse_lcm_log(log_bytes, "frame.lcmlog"));
  EXPECT_TRUE(has_problem(log, "event 1 on HYBRIDSIM_FRAME does not decode as hybridsim.frame_t"));
  EXPECT_EQ(log.frames.size(), 2u);
}

TEST(LcmLogDamage, ACorruptSequenceNumberIsSkippedNotCountedAsBillionsMissing) {
  std::string log_bytes;
  for (int i = 0; i < 5; ++i) {
    frame_t f = frame(i);
    if (i == 2) f.seq = INT64_MIN + 17;  // the kind of value a flipped high byte gives
    if (i == 3) f.seq = INT64_MAX;       // and its positive twin: more than the frame index
    log_bytes += event(i, "HYBRIDSIM_FRAME", encoded(f));
  }
  const LcmLog log = parse_lcm_log(log_bytes, "seq.lcmlog");
  EXPECT_TRUE(
      has_problem(log, "2 frames with impossible numbering (the first: seq -9223372036854775791, frame 2"))
      << (log.problems.empty() ? "" : log.problems.back().what);
  EXPECT_EQ(log.frames.size(), 3u);
  EXPECT_EQ(log.missing, 2);  // seq 2 and 3: a gap of two, not a negative or astronomical count
  ASSERT_EQ(log.gaps.size(), 1u);
  EXPECT_EQ(log.gaps[0].after_seq, 1);
}

TEST(LcmLogDamage, ALogWhoseOnlyFrameIsDamagedHasNoFrames) {
  // Found by fuzz_lcm_log: with every frame left out, the layout was taken from a frame
  // that was not there (an index past the end, UBSan).
  frame_t f = frame(0);
  f.seq = -5;
  const LcmLog log = parse_lcm_log(event(0, "HYBRIDSIM_FRAME", encoded(f)), "one.lcmlog");
  EXPECT_EQ(log.frames.size(), 0u);
  EXPECT_EQ(log.frames.width(), 0u);
  EXPECT_TRUE(has_problem(log, "1 frame with impossible numbering (the first: seq -5, frame 0"));
  EXPECT_NO_THROW(analyze_lcm_log(log));
}

TEST(LcmLogDamage, ALengthPastTheEndOfTheFileIsReportedAsTruncated) {
  std::string e = event(0, "HYBRIDSIM_FRAME", encoded(frame(0)));
  e = e.substr(0, e.size() - 10);
  const LcmLog log = parse_lcm_log(e, "cut.lcmlog");
  EXPECT_TRUE(has_problem(log, "event 0 is truncated"));
  EXPECT_EQ(log.frames.size(), 0u);
}

run_t end_run(const std::string& summary_json) {
  run_t r{};
  r.status = "end";
  r.clock = "realtime";
  r.loop = "builtin";
  r.frame_s = 0.01;
  r.a = 6.283185307179586;
  r.zeta = 0.2;
  r.frames_total = r.frames_done = 4;
  r.completed = true;
  r.publish_every = 1;
  r.batch = 1;
  r.config_json = R"({"adc_range": "ten volts"})";  // not a number: left out, not thrown
  r.summary_json = summary_json;
  return r;
}

TEST(LcmLogDamage, FramesWithoutAChannelAreNotMeasuredAndOddSummaryFieldsAreIgnored) {
  std::string log_bytes;
  for (int i = 0; i < 4; ++i) {
    frame_t f = frame(i);
    f.nchannels = 0;
    f.raw.clear(), f.adc.clear(), f.updated.clear();
    log_bytes += event(i, "HYBRIDSIM_FRAME", encoded(f));
  }
  // A startup grace of 1e300 and a frames_offered that is a string: neither may be converted.
  log_bytes +=
      event(4, "HYBRIDSIM_RUN",
            encoded(end_run(R"({"timing": {"startup_grace": 1e300}, "lcm": {"frames_offered": "4"}})")));
  const LcmLog log = parse_lcm_log(log_bytes, "nochannel.lcmlog");
  ASSERT_EQ(log.frames.size(), 4u);
  LogAnalysis a;
  ASSERT_NO_THROW(a = analyze_lcm_log(log));
  EXPECT_TRUE(a.json["measured"].is_null());
  EXPECT_EQ(a.json["measured_note"],
            "the frames have no ADC channel (channel 0's raw value is what is measured)");
  EXPECT_EQ(a.json["timing"]["startup_grace"], 0);
}

TEST(LcmLogDamage, ARunMessageWithAZeroStringLengthIsSkipped) {
  // Found by fuzz_lcm_log: LCM's decoder assigns (length - 1) characters, so a length of 0
  // threw basic_string::_M_replace out of the whole analysis, and INT_MIN overflowed the
  // subtraction (UBSan). The last string (summary_json) is checked too.
  const std::string good = encoded(end_run("{}"));
  const std::size_t status_len = 8 + 8 + 8;             // fingerprint, seq, wall_time_ns
  const std::size_t summary_len = good.size() - 4 - 3;  // its length, then "{}" and the NUL
  for (const auto& [at, value] : {std::pair{status_len, 0u}, std::pair{status_len, 0x80000000u},
                                  std::pair{summary_len, 0x80000000u}, std::pair{summary_len, 4u}}) {
    const std::string log_bytes = event(0, "HYBRIDSIM_FRAME", encoded(frame(0))) +
                                  event(1, "HYBRIDSIM_RUN", with_be32(good, at, value)) +
                                  event(2, "HYBRIDSIM_FRAME", encoded(frame(1)));
    LcmLog log;
    ASSERT_NO_THROW(log = parse_lcm_log(log_bytes, "run.lcmlog"));
    EXPECT_TRUE(has_problem(log, "event 1 on HYBRIDSIM_RUN does not decode as hybridsim.run_t"))
        << at << " " << value;
    EXPECT_FALSE(log.last_run.has_value());
    EXPECT_EQ(log.frames.size(), 2u);
  }
  // The same message whole decodes.
  const LcmLog whole = parse_lcm_log(event(0, "HYBRIDSIM_RUN", good), "run.lcmlog");
  ASSERT_TRUE(whole.last_run.has_value());
  EXPECT_EQ(whole.last_run->summary_json, "{}");
}

TEST(LcmLogDamage, InvalidUtf8InARunMessageBecomesReplacementCharactersInTheAnalysis) {
  // A damaged string still decodes; its bytes went into the analysis JSON, whose dump()
  // (analyze --json) then threw type_error 316 and the analysis was lost.
  run_t r = end_run("{}");
  r.status = "en\xff";
  r.clock = "real\xfe\xfftime";
  const std::string log_bytes =
      event(0, "HYBRIDSIM_FRAME", encoded(frame(0))) + event(1, "HYBRIDSIM_RUN", encoded(r));
  const LcmLog log = parse_lcm_log(log_bytes, "bad\xc3.lcmlog");
  ASSERT_TRUE(log.last_run.has_value());
  const LogAnalysis a = analyze_lcm_log(log);
  ASSERT_NO_THROW((void)a.json.dump());
  const std::string fffd = "\xEF\xBF\xBD";  // U+FFFD in UTF-8
  EXPECT_EQ(a.json["run"]["status"], "en" + fffd);
  EXPECT_EQ(a.json["run"]["clock"], "real" + fffd + fffd + "time");
  EXPECT_EQ(a.json["log"]["path"], "bad" + fffd + ".lcmlog");
}

TEST(LcmLogDamage, FramesPastTheEndMessagesCountAreLeftOut) {
  std::string log_bytes;
  for (int i = 0; i < 6; ++i) log_bytes += event(i, "HYBRIDSIM_FRAME", encoded(frame(i)));
  log_bytes += event(6, "HYBRIDSIM_RUN", encoded(end_run(R"({"lcm": {"frames_offered": 4}})")));
  const LcmLog log = parse_lcm_log(log_bytes, "past.lcmlog");
  EXPECT_EQ(log.frames.size(), 4u);
  EXPECT_EQ(log.missing, 0);
  EXPECT_TRUE(
      has_problem(log,
                  "2 frames with impossible numbering (the first: seq 4, frame 4; a sequence number is at "
                  "least 0, at most the frame index, below the 4 frames offered), skipped"));
}

// Issue 26, item 2: one problem per sync word made a 32 MB file of them 8M problems (1.61
// GB, 14 s) and a valid log with 8 MB of them in the middle a 422 MB JSON of 2,094,621
// problems. A run of damage between two whole events is one problem, naming its bytes.
std::string sync_words(std::size_t bytes) {
  std::string s;
  s.reserve(bytes);
  while (s.size() + 4 <= bytes) put_be(s, 0xEDA1DA01u, 4);
  return s;
}

TEST(LcmLogDamage, AFileOfRepeatedSyncWordsIsOneProblem) {
  const std::string bytes = sync_words(8u << 20);  // 2M sync words
  const LcmLog log = parse_lcm_log(bytes, "syncs.lcmlog");
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.problems_unlisted, 0);
  EXPECT_EQ(log.events, 0);
  // Every sync word is a header whose channel length (the next sync word) is absurd.
  EXPECT_NE(log.problems[0].what.find("bytes 0 to " + std::to_string(bytes.size()) + ": damaged (" +
                                      std::to_string(bytes.size() / 4 - 6) + " corrupt event headers"),
            std::string::npos)
      << log.problems[0].what;
}

TEST(LcmLogDamage, SyncWordsInTheMiddleOfAValidLogAreOneProblemAndTheFramesAroundAreKept) {
  std::string head, tail;
  for (int i = 0; i < 50; ++i) head += event(i, "HYBRIDSIM_FRAME", encoded(frame(i)));
  for (int i = 50; i < 100; ++i) tail += event(i, "HYBRIDSIM_FRAME", encoded(frame(i)));
  // A torn write: some garbage, then 1 MB of sync words, then more garbage.
  const std::string junk = "xyz" + sync_words(1u << 20) + "abcdefg";
  const LcmLog log = parse_lcm_log(head + junk + tail, "middle.lcmlog");
  EXPECT_EQ(log.frames.size(), 100u);
  EXPECT_EQ(log.events, 100);
  EXPECT_EQ(log.missing, 0);
  ASSERT_EQ(log.problems.size(), 1u) << log.problems[1].what;
  EXPECT_EQ(log.problems[0].offset, head.size());
  EXPECT_NE(log.problems[0].what.find("bytes " + std::to_string(head.size()) + " to " +
                                      std::to_string(head.size() + junk.size()) + ": damaged ("),
            std::string::npos)
      << log.problems[0].what;
}

TEST(LcmLogDamage, ProblemsAreListedToACapAndTheRestCounted) {
  // 3000 events that do not decode, each between two good ones: 3000 separate problems.
  std::string bytes;
  std::string bad = encoded(frame(1));
  bad[8 + 6 * 8 + 2] = '\xff';  // nstates = -1
  std::int64_t ev = 0;
  for (int i = 0; i < 3000; ++i) {
    bytes += event(ev++, "HYBRIDSIM_FRAME", encoded(frame(i)));
    bytes += event(ev++, "HYBRIDSIM_FRAME", bad);
  }
  const LcmLog log = parse_lcm_log(bytes, "many.lcmlog");
  EXPECT_EQ(log.frames.size(), 3000u);
  ASSERT_EQ(log.problems.size(), LcmLog::kListedProblems + 1);
  EXPECT_EQ(log.problems_unlisted, 3000 - static_cast<std::int64_t>(LcmLog::kListedProblems));
  EXPECT_NE(log.problems.back().what.find("and 2000 more problems not listed (the first 1000 are)"),
            std::string::npos)
      << log.problems.back().what;
  EXPECT_EQ(lcm_log_json(log)["problems_unlisted"], 2000);
}

// Issue 26, item 10: `analyze` exited 0 on content no run writes. Each is a named problem
// (so analyze exits 1), and what is whole is still analysed.
run_t run_message(const std::string& status, std::int64_t done) {
  run_t m{};
  m.status = status;
  m.loop = "builtin";
  m.clock = "virtual";
  m.frame_s = 0.01;
  m.a = 6.283185307179586;
  m.zeta = 0.2;
  m.frames_total = 100;
  m.frames_done = done;
  m.completed = status == "end";
  m.publish_every = 1;
  m.batch = 1;
  m.config_json = "{}";
  m.summary_json = "";
  return m;
}

TEST(LcmLogDamage, NonFiniteOrAbsurdValuesAreDamageNotADivergedResponse) {
  std::string bytes;
  for (int i = 0; i < 40; ++i) {
    frame_t f = frame(i);
    if (i >= 10 && i < 15) f.raw = {std::nan("")};
    if (i == 20) f.raw = {1e308};
    if (i == 30) f.dac = {-std::numeric_limits<double>::infinity()};
    bytes += event(i, "HYBRIDSIM_FRAME", encoded(f));
  }
  const LcmLog log = parse_lcm_log(bytes, "nan.lcmlog");
  EXPECT_TRUE(
      has_problem(log, "7 frames with a value no run produces (the first: seq 10, frame 10, raw[0] = nan"))
      << (log.problems.empty() ? "" : log.problems.front().what);
  EXPECT_EQ(log.frames.size(), 33u);
  EXPECT_EQ(log.missing, 7);
}

TEST(LcmLogDamage, ARunMessageWithImpossibleFieldsIsNamedAndNotBelieved) {
  struct Case {
    run_t end;
    std::string named;
  };
  std::vector<Case> cases;
  cases.push_back({run_message("end", INT64_MIN), "frames_done -9223372036854775808 (a count is >= 0)"});
  run_t zero = run_message("end", 100);
  zero.frame_s = 0;
  cases.push_back({zero, "frame_s 0 (a frame time is > 0)"});
  run_t nan_frame = run_message("end", 100);
  nan_frame.frame_s = std::nan("");
  cases.push_back({nan_frame, "frame_s nan (a frame time is > 0)"});
  run_t every = run_message("end", 100);
  every.publish_every = 0;
  cases.push_back({every, "publish_every 0 (it is >= 1)"});
  for (const auto& c : cases) {
    SCOPED_TRACE(c.named);
    std::string bytes = event(0, "HYBRIDSIM_RUN", encoded(run_message("start", 0)));
    for (int i = 0; i < 100; ++i) bytes += event(i + 1, "HYBRIDSIM_FRAME", encoded(frame(i)));
    bytes += event(101, "HYBRIDSIM_RUN", encoded(c.end));
    const LcmLog log = parse_lcm_log(bytes, "run.lcmlog");
    EXPECT_TRUE(has_problem(log, "event 101 on HYBRIDSIM_RUN: a run message with " + c.named + ", skipped"))
        << (log.problems.empty() ? "" : log.problems.front().what);
    ASSERT_TRUE(log.last_run.has_value());
    EXPECT_EQ(log.last_run->status, "start");  // the damaged end message is not the run's end
  }
}

TEST(LcmLogDamage, ASecondRunUnderTheSameSequenceNumbersIsNamedNotDroppedAsDuplicates) {
  std::string bytes;
  std::int64_t ev = 0;
  for (int i = 0; i < 50; ++i) {
    bytes += event(ev++, "HYBRIDSIM_FRAME", encoded(frame(i)));
    frame_t other = frame(i);
    other.raw = {0.5 + 0.001 * i};  // another run: other values under the same numbers
    bytes += event(ev++, "HYBRIDSIM_FRAME", encoded(other));
    if (i % 10 == 0) bytes += event(ev++, "HYBRIDSIM_FRAME", encoded(frame(i)));  // a true duplicate
  }
  const LcmLog log = parse_lcm_log(bytes, "two-runs.lcmlog");
  EXPECT_EQ(log.frames.size(), 50u);
  // frame(0)'s copy has the same values as frame(0): raw 0.5 (i = 0), so only 49 conflict;
  // the 5 repeats of the first are duplicates.
  EXPECT_TRUE(has_problem(
      log, "49 frames under a sequence number another frame of other values has (the first: seq 1"))
      << (log.problems.empty() ? "" : log.problems.front().what);
  EXPECT_EQ(log.duplicates, 6);
}

// Issue 26, item 9: a stop request (a signal in `hybridsim analyze`) ends the reading
// between events; what was read is kept and the log says where it stopped.
TEST(LcmLogDamage, AStopRequestEndsTheReadingAndKeepsWhatWasRead) {
  std::string bytes;
  for (int i = 0; i < 20000; ++i) bytes += event(i, "HYBRIDSIM_FRAME", encoded(frame(i)));
  const std::atomic<bool> stop{true};
  const LcmLog log = parse_lcm_log(bytes, "stopped.lcmlog", "HYBRIDSIM", &stop);
  EXPECT_TRUE(log.stopped);
  // Looked at every 4096 events: the first 4095 were read, whole and in order.
  EXPECT_EQ(log.frames.size(), 4095u);
  EXPECT_EQ(log.frames.seq.back(), 4094);
  const std::size_t one = bytes.size() / 20000;
  EXPECT_EQ(log.stopped_at, 4095 * one);
  EXPECT_TRUE(has_problem(log, "reading stopped by a signal at byte " + std::to_string(4095 * one) + " of " +
                                   std::to_string(bytes.size())));
  const std::atomic<bool> go{false};
  EXPECT_EQ(parse_lcm_log(bytes, "whole.lcmlog", "HYBRIDSIM", &go).frames.size(), 20000u);
}

// The same damage through `hybridsim analyze`: named among the problems, exit 1 (each
// exited 0 before: "unstable: the response diverged", "completed", silent duplicates).
TEST(LcmLogDamage, AnalyzeExitsOneNamingEachKindOfDamagedContent) {
  const std::string dir = "/tmp/hybridsim-damaged-content-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::FILE* f = std::fopen((dir + "/" + name).c_str(), "wb");
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
    return dir + "/" + name;
  };
  auto whole_run = [](const std::function<void(int, frame_t&)>& damage, const run_t& end) {
    std::string b = event(0, "HYBRIDSIM_RUN", encoded(run_message("start", 0)));
    for (int i = 0; i < 100; ++i) {
      frame_t f = frame(i);
      damage(i, f);
      b += event(i + 1, "HYBRIDSIM_FRAME", encoded(f));
    }
    return b + event(101, "HYBRIDSIM_RUN", encoded(end));
  };
  const run_t end = run_message("end", 100);
  struct Case {
    std::string file, bytes, named;
  };
  run_t min_end = end;
  min_end.frames_done = INT64_MIN;
  run_t zero_end = end;
  zero_end.frame_s = 0;
  const std::vector<Case> cases{
      {"nan.lcmlog",
       whole_run(
           [](int i, frame_t& f) {
             if (i == 40) f.raw = {std::nan("")};
           },
           end),
       "1 frame with a value no run produces (the first: seq 40, frame 40, raw[0] = nan"},
      {"huge.lcmlog",
       whole_run(
           [](int i, frame_t& f) {
             if (i == 40) f.raw = {1e308};
           },
           end),
       "raw[0] = 1e+308"},
      {"min.lcmlog", whole_run([](int, frame_t&) {}, min_end), "frames_done -9223372036854775808"},
      {"zero.lcmlog", whole_run([](int, frame_t&) {}, zero_end), "frame_s 0 (a frame time is > 0)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const auto r = run_cli("analyze " + write(c.file, c.bytes));
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find(c.named), std::string::npos) << r.out;
  }
  // Two runs under one set of numbers.
  std::string two = whole_run([](int, frame_t&) {}, end);
  for (int i = 0; i < 100; ++i) {
    frame_t f = frame(i);
    f.raw = {0.25};
    two += event(200 + i, "HYBRIDSIM_FRAME", encoded(f));
  }
  const auto r = run_cli("analyze " + write("two.lcmlog", two));
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("100 frames under a sequence number another frame of other values has"),
            std::string::npos)
      << r.out;
}

}  // namespace
