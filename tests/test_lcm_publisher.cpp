// LCM telemetry without a network: memq:// (in process) and file:// (a log), the
// `hybridsim analyze` round trip, damaged logs, bad URLs.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"
#include "hybridsim/telemetry/report.hpp"
#include "hybridsim/run_t.hpp"
#include "test_lcm_helpers.hpp"

namespace {

using namespace hybridsim;

// Real-time runs publish on LCM's default URL unless told otherwise, and this test binary
// (and every hybridsim it starts) must never publish on the host's network (udpm://):
// default LCM to the in-process memq:// here. Tests that need udpm:// name it explicitly
// and run inside a private network namespace (test_lcm_udpm.cpp).
const int kDefaultUrl = setenv("LCM_DEFAULT_URL", "memq://", 1);

LoopSpec small_loop(double frame_s = 2e-3, double duration_s = 1.0) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = frame_s;
  s.timing.duration_s = duration_s;
  s.solver.integrator = SolverSpec::Integrator::Exact;
  return s;
}

/// Everything a memq subscriber received.
struct Received {
  std::vector<frame_t> frames;
  std::vector<frame_batch_t> batches;
  std::vector<run_t> runs;
};

/// A typed LCM handler that keeps a copy of each message.
template <class Message>
void keep_message(const lcm::ReceiveBuffer*, const std::string&, const Message* m,
                  std::vector<Message>* into) {
  into->push_back(*m);
}

// The subscriptions use LCM's subscribeFunction (a plain function and a context pointer),
// not subscribe(channel, &Class::method, object): GCC 12's -fsanitize=vptr (part of
// -fsanitize=undefined) miscompiles the check of a call through a pointer to a non-virtual
// member function whose object expression reads a polymorphic object's member, which is
// exactly LCM's `(subs->handler->*subs->handlerMethod)(...)` (lcm-cpp-impl.hpp:88,
// LCMMHSubscription::cb_func): the vptr of `subs` is checked through a register that only
// the virtual-function branch sets, so UBSan reports garbage ("misaligned address", "null
// pointer", "invalid vptr" of type LCMMHSubscription) and aborts. LCM's code is valid and
// its user_data is right; clang 14 and GCC with -fno-sanitize=vptr accept it. Reproducer
// without LCM: struct B { virtual ~B(); }; struct S : B { H* h; void (H::*f)(); };
// (s->h->*s->f)(); compiled with g++-12 -fsanitize=undefined.

Received publish_over_memq(const LcmSettings& settings, Emulator& em,
                           std::vector<std::vector<double>>* raw = nullptr) {
  auto bus = std::make_shared<lcm::LCM>("memq://");
  EXPECT_TRUE(bus->good());
  Received got;
  const LcmChannels ch(settings.channel_prefix);
  bus->subscribeFunction(ch.frame, &keep_message<frame_t>, &got.frames);
  bus->subscribeFunction(ch.frames, &keep_message<frame_batch_t>, &got.batches);
  bus->subscribeFunction(ch.run, &keep_message<run_t>, &got.runs);
  struct Keep final : FrameSink {
    std::vector<std::vector<double>>* raw;
    void on_frame(const FrameRecord& r) override {
      if (raw) raw->push_back({r.digital->raw(0), r.digital->raw(1), r.dac[0], r.state[0]});
    }
  } keep;
  keep.raw = raw;
  {
    LcmPublisher pub(settings, em, config_json(em.spec()), bus);
    TeeSink tee;
    tee.add(&pub);
    tee.add(&keep);
    const RunStats r = em.run(&tee);
    EXPECT_TRUE(r.completed);
    nlohmann::json summary = summary_json(em.spec(), r);
    RunOutcome outcome;
    outcome.completed = r.completed;
    outcome.frames = r.frames;
    outcome.measured_ok = true;
    outcome.zeta_hat = 0.25;
    outcome.freq_ratio = 0.99;
    pub.finish(summary, outcome);
  }
  while (bus->handleTimeout(0) > 0) {
  }
  return got;
}

TEST(LcmPublisher, MemqDeliversEveryFrameInOrderWithStartAndEndRunMessages) {
  Emulator em(small_loop());
  LcmSettings s;
  s.url = "memq://";
  s.batch = 1;
  s.block_when_full = true;
  std::vector<std::vector<double>> truth;
  const Received got = publish_over_memq(s, em, &truth);
  ASSERT_EQ(got.frames.size(), 500u);
  EXPECT_TRUE(got.batches.empty());
  for (std::size_t i = 0; i < got.frames.size(); ++i) {
    const frame_t& f = got.frames[i];
    ASSERT_EQ(f.seq, static_cast<std::int64_t>(i));
    ASSERT_EQ(f.frame, static_cast<std::int64_t>(i));
    ASSERT_EQ(f.nchannels, 2);
    ASSERT_EQ(f.nfunctions, 1);
    ASSERT_EQ(f.nstates, 2);
    EXPECT_EQ(f.raw[0], truth[i][0]);
    EXPECT_EQ(f.raw[1], truth[i][1]);
    EXPECT_EQ(f.dac[0], truth[i][2]);
    EXPECT_EQ(f.state[0], truth[i][3]);
    EXPECT_DOUBLE_EQ(f.t, 2e-3 * static_cast<double>(i));
    EXPECT_GT(f.wall_time_ns, 1600000000LL * 1000000000LL);  // after 2020
  }
  ASSERT_GE(got.runs.size(), 2u);
  EXPECT_EQ(got.runs.front().status, "start");
  EXPECT_EQ(got.runs.back().status, "end");
  EXPECT_TRUE(got.runs.back().completed);
  EXPECT_EQ(got.runs.back().frames_published, 500);
  EXPECT_EQ(got.runs.back().frames_dropped, 0);
  EXPECT_EQ(got.runs.back().zeta_hat, 0.25);
  EXPECT_EQ(got.runs.back().freq_ratio, 0.99);
  EXPECT_EQ(got.runs.back().frame_s, 2e-3);
  const auto summary = nlohmann::json::parse(got.runs.back().summary_json);
  EXPECT_EQ(summary["lcm"]["frames_published"], 500);
  const auto config = nlohmann::json::parse(got.runs.front().config_json);
  EXPECT_EQ(config["channels"][0], "x");
}

TEST(LcmPublisher, BatchesCarryTheSameFramesAndPublishEverySkipsFrames) {
  Emulator em(small_loop());
  LcmSettings s;
  s.batch = 7;
  s.publish_every = 3;
  s.channel_prefix = "TEST";
  s.block_when_full = true;
  std::vector<std::vector<double>> truth;
  const Received got = publish_over_memq(s, em, &truth);
  EXPECT_TRUE(got.frames.empty());
  ASSERT_FALSE(got.batches.empty());
  std::int64_t expect_seq = 0;
  for (std::size_t b = 0; b < got.batches.size(); ++b) {
    const auto& m = got.batches[b];
    EXPECT_EQ(m.batch_seq, static_cast<std::int64_t>(b));
    EXPECT_LE(m.count, 7);
    if (b + 1 < got.batches.size()) EXPECT_EQ(m.count, 7);  // only the last may be partial
    for (int i = 0; i < m.count; ++i, ++expect_seq) {
      ASSERT_EQ(m.seq[i], expect_seq);
      ASSERT_EQ(m.frame[i], 3 * expect_seq);
      EXPECT_EQ(m.raw[i][0], truth[static_cast<std::size_t>(3 * expect_seq)][0]);
      EXPECT_EQ(m.dac[i][0], truth[static_cast<std::size_t>(3 * expect_seq)][2]);
    }
  }
  EXPECT_EQ(expect_seq, 167);  // frames 0, 3, ..., 498
  EXPECT_EQ(got.runs.back().batch, 7);
  EXPECT_EQ(got.runs.back().publish_every, 3);
}

TEST(LcmPublisher, AFullQueueDropsFramesAndCountsThemWithoutBlocking) {
  Emulator em(small_loop(1e-4, 2.0));  // 20000 frames as fast as possible
  auto bus = std::make_shared<lcm::LCM>("file:///dev/null?mode=w");
  ASSERT_TRUE(bus->good());
  LcmSettings s;
  s.batch = 1;
  s.queue_frames = 16;
  s.block_when_full = false;
  LcmPublisher pub(s, em, config_json(em.spec()), bus);
  em.run(&pub);
  pub.finish(nlohmann::json());
  const LcmStats st = pub.stats();
  EXPECT_EQ(st.frames_offered, 20000);
  EXPECT_EQ(st.frames_published + st.frames_dropped, 20000);
  EXPECT_LE(st.queue_high_water, 16u);
  EXPECT_EQ(pub.lcm_json()["frames_dropped"], st.frames_dropped);
}

TEST(LcmUrl, ChecksTheFormBeforeOpening) {
  EXPECT_NO_THROW(check_lcm_url("udpm://239.255.76.67:7667?ttl=0"));
  EXPECT_NO_THROW(check_lcm_url("udpm://239.1.2.3:1234"));
  EXPECT_NO_THROW(check_lcm_url("file:///tmp/x.lcmlog?mode=w"));
  EXPECT_NO_THROW(check_lcm_url("memq://"));
  EXPECT_THROW(check_lcm_url("bogus://x"), InputError);
  EXPECT_THROW(check_lcm_url("udpm://10.0.0.1:7667"), InputError);
  EXPECT_THROW(check_lcm_url("udpm://239.255.76.67:99999"), InputError);
  EXPECT_THROW(check_lcm_url("udpm://239.255.76.67:7667?ttl=x"), InputError);
  EXPECT_THROW(check_lcm_url("udpm://239.255.76.67:7667?colour=red"), InputError);
  EXPECT_THROW(check_lcm_url("239.255.76.67:7667"), InputError);
  EXPECT_THROW(check_lcm_url("file://"), InputError);
  EXPECT_EQ(lcm_auto_batch(1000), 1);
  EXPECT_EQ(lcm_auto_batch(10000), 10);
  EXPECT_EQ(lcm_auto_batch(0), 100);
}

TEST(LcmPublisher, WakesEveryFewMessagesAndRunsBelowTheLoopsPriorityInRealTime) {
  LcmSettings rt;
  rt.clock = Clock::Realtime;
  EXPECT_DOUBLE_EQ(lcm_publisher_period_s(rt, 100e-6, 10), 5e-3);  // 10 kHz, batch 10
  EXPECT_DOUBLE_EQ(lcm_publisher_period_s(rt, 1e-3, 1), 5e-3);     // 1 kHz, one per message
  EXPECT_DOUBLE_EQ(lcm_publisher_period_s(rt, 50e-6, 1), 0.5e-3);  // never busier than 2 kHz
  EXPECT_DOUBLE_EQ(lcm_publisher_period_s(rt, 0.1, 1), 5e-3);      // never lazier than 5 ms
  rt.publisher_period_s = 2e-3;
  EXPECT_DOUBLE_EQ(lcm_publisher_period_s(rt, 100e-6, 10), 2e-3);
  LcmSettings virt;
  EXPECT_DOUBLE_EQ(lcm_publisher_period_s(virt, 1.6e-3, 100), 100e-6);

  Emulator em(small_loop(1e-3, 0.05));
  auto bus = std::make_shared<lcm::LCM>("memq://");
  LcmSettings s;
  s.clock = Clock::Realtime;
  LcmPublisher pub(s, em, config_json(em.spec()), bus);
  const auto j = pub.finish(nlohmann::json());
  EXPECT_EQ(j["publisher_period_s"], 5e-3);
  EXPECT_EQ(j["publisher_nice"], 10);
}

// ---- file:// logs and `hybridsim analyze` ---------------------------------------------

struct Recorded {
  std::string dir, log, json, csv;
  nlohmann::json summary;
};

Recorded record(const std::string& extra = "") {
  Recorded r;
  r.dir = lcmtest::temp_dir();
  r.log = r.dir + "/run.lcmlog";
  r.json = r.dir + "/summary.json";
  r.csv = r.dir + "/frames.csv";
  const auto c = run_cli("--clock virtual --frame 1.6ms --update --duration 3s --lcm-url file://" + r.log +
                         " --json " + r.json + " --csv " + r.csv + " -q " + extra);
  EXPECT_EQ(c.code, 0) << c.err;
  r.summary = nlohmann::json::parse(slurp(r.json));
  return r;
}

TEST(LcmAnalyze, AFileLogReproducesTheRunsOwnMeasurementExactly) {
  const Recorded rec = record();
  ASSERT_TRUE(rec.summary["lcm"]["enabled"].get<bool>());
  EXPECT_EQ(rec.summary["lcm"]["frames_published"], 1875);
  EXPECT_EQ(rec.summary["lcm"]["frames_dropped"], 0);
  const auto a = run_cli("analyze " + rec.log + " --json -");
  ASSERT_EQ(a.code, 0) << a.err;
  const auto j = nlohmann::json::parse(a.out);
  EXPECT_EQ(j["log"]["frames"], 1875);
  EXPECT_EQ(j["log"]["missing"], 0);
  EXPECT_TRUE(j["log"]["problems"].empty());
  EXPECT_TRUE(j["measured_segment"]["whole_run"].get<bool>());
  ASSERT_TRUE(rec.summary["measured"]["ok"].get<bool>()) << rec.summary["measured"].dump();
  for (const char* k : {"zeta_hat", "freq_ratio"}) {
    EXPECT_NEAR(j["measured"][k].get<double>(), rec.summary["measured"][k].get<double>(), 1e-9) << k;
    EXPECT_LE(j["agreement"][k].get<double>(), 1e-9) << k;
  }
  EXPECT_EQ(j["measured"], rec.summary["measured"]);  // in fact identical
}

TEST(LcmAnalyze, CsvExportHasTheRunsColumnsThenSequenceAndTiming) {
  const Recorded rec = record("--publish-every 1");
  const std::string out = rec.dir + "/analyzed.csv";
  const auto a = run_cli("analyze " + rec.log + " -q --csv " + out);
  ASSERT_EQ(a.code, 0) << a.err;
  std::istringstream live(slurp(rec.csv)), back(slurp(out));
  std::string l, b;
  std::size_t rows = 0;
  while (std::getline(live, l)) {
    ASSERT_TRUE(std::getline(back, b));
    ASSERT_EQ(b.substr(0, l.size()), l) << "row " << rows;  // the same text, then more columns
    ++rows;
  }
  EXPECT_EQ(rows, 1876u);
  EXPECT_FALSE(std::getline(back, b));
  std::istringstream back2(slurp(out));
  std::getline(back2, b);
  EXPECT_NE(b.find(",seq,wall_time_ns,wake_latency_us,compute_us,overrun"), std::string::npos) << b;
}

TEST(LcmAnalyze, ATruncatedLogIsReportedWithItsOffsetAndTheWholePartAnalysed) {
  const Recorded rec = record();
  std::string bytes = slurp(rec.log);
  const std::string cut = rec.dir + "/cut.lcmlog";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2 + 13);
  const auto a = run_cli("analyze " + cut + " --json -");
  EXPECT_EQ(a.code, 1) << a.err;
  const auto j = nlohmann::json::parse(a.out);
  ASSERT_EQ(j["log"]["problems"].size(), 1u) << j["log"].dump();
  const std::string what = j["log"]["problems"][0]["what"];
  EXPECT_NE(what.find("truncated"), std::string::npos) << what;
  EXPECT_NE(what.find("byte "), std::string::npos) << what;
  EXPECT_GT(j["log"]["frames"].get<int>(), 100);
  EXPECT_FALSE(j["measured_segment"]["whole_run"].get<bool>());
  EXPECT_TRUE(j["measured"].is_object());
  EXPECT_NE(a.err.find("truncated"), std::string::npos)
      << a.err;  // the human report goes to stderr with --json -
}

TEST(LcmAnalyze, ACorruptRegionIsSkippedReportedAndTheFramesAroundItKept) {
  const Recorded rec = record("--lcm-batch 1");
  std::string bytes = slurp(rec.log);
  const std::size_t at = bytes.size() / 3;
  for (std::size_t i = 0; i < 300; ++i) bytes[at + i] = static_cast<char>(0x5a ^ (i * 7));
  const std::string bad = rec.dir + "/corrupt.lcmlog";
  std::ofstream(bad, std::ios::binary) << bytes;
  const auto a = run_cli("analyze " + bad + " --json -");
  EXPECT_EQ(a.code, 1) << a.err;
  const auto j = nlohmann::json::parse(a.out);
  ASSERT_GE(j["log"]["problems"].size(), 1u);
  const std::uint64_t off = j["log"]["problems"][0]["offset"];
  EXPECT_GE(off + 400, at);
  EXPECT_LE(off, at + 300);
  EXPECT_GE(j["log"]["missing"].get<int>(), 1);
  EXPECT_GE(j["log"]["gaps"].size(), 1u);
  EXPECT_TRUE(j["log"]["end_message"].get<bool>());  // read on after the damage
  EXPECT_GT(j["log"]["frames"].get<int>(), 1800);
  EXPECT_TRUE(j["measured"].is_object());
}

TEST(LcmAnalyze, NotALogOrMissingFileIsBadInput) {
  const std::string dir = lcmtest::temp_dir();
  std::ofstream(dir + "/junk") << "this is not an LCM log at all\n";
  for (const std::string& args : {"analyze " + dir + "/junk", "analyze " + dir + "/absent.lcmlog"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("hybridsim: error: ", 0), 0u) << r.err;
  }
}

TEST(LcmCli, BadUrlsExitTwoWithOneLine) {
  for (const std::string& url :
       {"bogus://x", "udpm://10.1.2.3:7667", "udpm://239.255.76.67:99999", "notaurl"}) {
    const auto r = run_cli("--clock virtual --duration 0.1s --lcm-url '" + url + "'");
    EXPECT_EQ(r.code, 2) << url << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("--lcm-url"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--no-lcm"), std::string::npos) << r.err;
  }
  const auto r = run_cli("--clock virtual --duration 0.1s --lcm-url file:///nonexistent/dir/x.lcmlog");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("hybridsim: error: --lcm-url"), std::string::npos) << r.err;
}

TEST(LcmCli, NoLcmRunsOnAndVirtualRunsDoNotPublishByDefault) {
  const auto r = run_cli("--clock realtime --duration 0.2s --no-lcm --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["lcm"]["enabled"].get<bool>());
  const auto d = run_cli("--clock virtual --duration 0.2s --json -");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_FALSE(nlohmann::json::parse(d.out)["lcm"]["enabled"].get<bool>());
  const auto both = run_cli("--clock virtual --duration 0.2s --no-lcm --lcm-url memq://");
  EXPECT_EQ(both.code, 2) << both.err;
  const auto rt =
      run_cli("--clock realtime --duration 0.2s --json -");  // on by default: LCM_DEFAULT_URL (memq:// here)
  ASSERT_EQ(rt.code, 0) << rt.err;
  const auto l = nlohmann::json::parse(rt.out)["lcm"];
  EXPECT_TRUE(l["enabled"].get<bool>());
  EXPECT_EQ(l["url"], "memq://");
  EXPECT_EQ(l["frames_published"].get<int>() + l["frames_dropped"].get<int>(), 125);
}

TEST(LcmAnalyze, ARealTimeRunsLogReproducesItsMeasurementAndTiming) {
  const std::string dir = lcmtest::temp_dir();
  const auto c = run_cli("--clock realtime --frame 1ms --duration 0.5s --integrator exact --lcm-url file://" +
                         dir + "/rt.lcmlog --json " + dir + "/rt.json -q");
  ASSERT_EQ(c.code, 0) << c.err;
  const auto live = nlohmann::json::parse(slurp(dir + "/rt.json"));
  ASSERT_EQ(live["lcm"]["frames_dropped"], 0);
  const auto a = run_cli("analyze " + dir + "/rt.lcmlog --json -");
  ASSERT_EQ(a.code, 0) << a.err;
  const auto j = nlohmann::json::parse(a.out);
  EXPECT_EQ(j["log"]["frames"], 500);
  EXPECT_EQ(j["measured"], live["measured"]);
  EXPECT_TRUE(j["timing_matches_live"].get<bool>()) << j["timing"].dump() << "\n" << live["timing"].dump();
  for (const char* k : {"wake_latency_us", "compute_us"})
    for (const char* q : {"count", "p50", "p99", "max", "mean"})
      EXPECT_EQ(j["timing"][k][q], live["timing"][k][q]) << k << " " << q;
}

}  // namespace
