// analyze_lcm_log (lcm_log.hpp): a recorded run measured again as the live run measured itself.
#include "hybridsim/telemetry/lcm_log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

#include "hybridsim/realtime/timing_stats.hpp"

namespace hybridsim {

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
/// Text from the file (or a path) as a JSON string: a damaged message may hold any bytes,
/// which dump() would refuse (type_error 316); invalid UTF-8 becomes U+FFFD.
nlohmann::json utf8_text(const std::string& s) {
  return nlohmann::json::parse(
      nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}
}  // namespace

nlohmann::json lcm_log_json(const LcmLog& log) {
  const auto& F = log.frames;
  nlohmann::json problems = nlohmann::json::array();
  for (const auto& p : log.problems)
    problems.push_back({{"offset", p.offset},
                        {"event", p.event >= 0 ? nlohmann::json(p.event) : nlohmann::json()},
                        {"what", utf8_text(p.what)}});
  nlohmann::json gaps = nlohmann::json::array();
  for (const auto& g : log.gaps)
    gaps.push_back({{"after_seq", g.after_seq >= 0 ? nlohmann::json(g.after_seq) : nlohmann::json()},
                    {"missing", g.missing},
                    {"frame_before", g.frame_before >= 0 ? nlohmann::json(g.frame_before) : nlohmann::json()},
                    {"frame_after", g.frame_after >= 0 ? nlohmann::json(g.frame_after) : nlohmann::json()}});
  return {{"path", utf8_text(log.path)},
          {"bytes", log.bytes},
          {"events", log.events},
          {"frame_messages", log.frame_messages},
          {"other_events", log.other_events},
          {"run_messages", !log.last_run ? nlohmann::json(0)
                           : log.last_run->seq >= 0 && log.last_run->seq < INT64_MAX
                               ? nlohmann::json(log.last_run->seq + 1)
                               : nlohmann::json()},
          {"end_message", log.last_run && log.last_run->status == "end"},
          {"frames", F.size()},
          {"first_frame", F.size() ? nlohmann::json(F.frame.front()) : nlohmann::json()},
          {"last_frame", F.size() ? nlohmann::json(F.frame.back()) : nlohmann::json()},
          {"missing", log.missing},
          {"gaps", gaps},
          {"duplicates", log.duplicates},
          {"mixed_shapes", log.mixed_shapes},
          {"problems", problems},
          {"problems_unlisted", log.problems_unlisted}};
}

LogAnalysis analyze_lcm_log(const LcmLog& log) {
  LogAnalysis out;
  const auto& F = log.frames;
  nlohmann::json j;
  j["log"] = lcm_log_json(log);

  const run_t* run = log.last_run ? &*log.last_run : nullptr;
  nlohmann::json summary;
  if (run && !run->summary_json.empty()) summary = nlohmann::json::parse(run->summary_json, nullptr, false);
  if (summary.is_discarded()) summary = nlohmann::json();
  j["config"] = run ? nlohmann::json::parse(run->config_json, nullptr, false) : nlohmann::json();
  if (j["config"].is_discarded()) j["config"] = nullptr;
  j["run"] = run ? nlohmann::json{{"status", utf8_text(run->status)},
                                  {"clock", utf8_text(run->clock)},
                                  {"frame_s", run->frame_s},
                                  {"frames_total", run->frames_total},
                                  {"frames_done", run->frames_done},
                                  {"completed", run->completed},
                                  {"publish_every", run->publish_every},
                                  {"batch", run->batch}}
                 : nlohmann::json();

  // Timing of the logged frames, counted as the real-time runner counts (timing_stats.hpp):
  // computed frames from the startup grace on, in frame order.
  const nlohmann::json live_timing =
      summary.is_object() && summary.contains("timing") ? summary["timing"] : nlohmann::json();
  if (run && log.clock == Clock::Realtime) {
    std::int64_t grace = 0;
    // An integer only: a recorded 1e300 would overflow the conversion.
    if (live_timing.is_object() && live_timing.contains("startup_grace") &&
        live_timing["startup_grace"].is_number_integer())
      grace = live_timing["startup_grace"].get<std::int64_t>();
    auto wake = std::make_unique<LatencyHistogram>(), comp = std::make_unique<LatencyHistogram>();
    std::int64_t overruns = 0, slips = 0, counted = 0;
    for (std::size_t i = 0; i < F.size(); ++i) {
      const auto& t = F.timing[i];
      if (F.frame[i] < grace) continue;
      ++counted;
      if (!t.computed) {
        ++slips;
        continue;
      }
      wake->add(t.wake_latency_us);
      comp->add(t.compute_us);
      overruns += t.overrun ? 1 : 0;
    }
    j["timing"] = {{"frames", counted},
                   {"startup_grace", grace},
                   {"wake_latency_us", latency_json(wake->summary())},
                   {"compute_us", latency_json(comp->summary())},
                   {"overruns", overruns},
                   {"slips", slips}};
    if (live_timing.is_object()) {
      bool same = true;
      for (const char* k : {"wake_latency_us", "compute_us"})
        for (const char* q : {"count", "p50", "p99", "max"})
          same = same && live_timing.contains(k) && live_timing[k].is_object() &&
                 live_timing[k].contains(q) && live_timing[k][q] == j["timing"][k][q];
      for (const char* k : {"overruns", "slips"})
        same = same && live_timing.contains(k) && live_timing[k] == j["timing"][k];
      j["timing_matches_live"] = same;
    }
  } else {
    j["timing"] = nullptr;  // virtual runs have no timing
  }

  // Measurement: the longest stretch of consecutive published frames.
  if (!run) {
    j["measured"] = nullptr;
    j["measured_note"] = "no hybridsim run message (" + LcmChannels("HYBRIDSIM").run +
                         " or the given prefix) in the log: frame time, a and zeta unknown";
  } else if (F.size() == 0) {
    j["measured"] = nullptr;
    j["measured_note"] = "no frames in the log";
  } else if (F.nchannels == 0) {
    j["measured"] = nullptr;
    j["measured_note"] = "the frames have no ADC channel (channel 0's raw value is what is measured)";
  } else {
    std::size_t best = 0, best_len = 0;
    for (std::size_t i = 0; i < F.size();) {
      std::size_t k = i + 1;
      while (k < F.size() && F.seq[k] == F.seq[k - 1] + 1) ++k;
      if (k - i > best_len) best = i, best_len = k - i;
      i = k;
    }
    const int every = std::max(1, run->publish_every);
    std::vector<double> y(best_len);
    std::int64_t left_range = -1;
    const double range =
        j["config"].is_object() && j["config"].contains("adc_range") && j["config"]["adc_range"].is_number()
            ? j["config"]["adc_range"].get<double>()
            : kNaN;
    for (std::size_t i = 0; i < best_len; ++i) {
      y[i] = F.raw(best + i, 0);
      if (left_range < 0 && std::isfinite(range))
        for (std::size_t k = 0; k < F.nchannels; ++k)
          if (!(std::abs(F.raw(best + i, k)) <= range)) {
            left_range = F.frame[best + i];
            break;
          }
    }
    out.segment_first_frame = F.frame[best];
    out.segment_frames = static_cast<std::int64_t>(best_len);
    const bool has_end = run->status == "end";
    const std::int64_t frames_done = run->frames_done;
    const std::int64_t expected =
        frames_done / every + (frames_done % every > 0 ? 1 : 0);  // rounded up, no overflow
    out.measured_whole = has_end && F.frame[best] == 0 && static_cast<std::int64_t>(best_len) == expected;
    Measurement m = measure(y, run->frame_s * every, run->a, run->zeta);
    // As the live run does (run_command): a run that stopped early is divergent, and the
    // frame its channels left the ADC range is reported.
    const bool completed = has_end ? run->completed : true;
    // Recorded frame indices may be anything up to INT64_MAX: an overflowing one is not known.
    if (m.diverged_frame >= 0 &&
        (__builtin_mul_overflow(m.diverged_frame, std::int64_t{every}, &m.diverged_frame) ||
         __builtin_add_overflow(m.diverged_frame, F.frame[best], &m.diverged_frame)))
      m.diverged_frame = -1;
    if (m.diverged_frame < 0 && (m.divergent || !completed)) m.diverged_frame = left_range;
    if (!completed) m.divergent = true;
    out.measured = m;
    j["measured"] = measured_json(m);
    j["measured_segment"] = {{"first_frame", F.frame[best]},
                             {"frames", best_len},
                             {"sample_interval_s", run->frame_s * every},
                             {"whole_run", out.measured_whole}};
  }

  // The live run's own figures, for comparison.
  j["theory"] = summary.is_object() && summary.contains("theory") ? summary["theory"] : nlohmann::json();
  nlohmann::json live;
  if (summary.is_object() && summary.contains("measured") && summary["measured"].is_object()) {
    live = summary["measured"];
    if (out.measured.ok && out.measured.oscillatory) {
      auto diff = [&](const char* k, double v) {
        return live.contains(k) && live[k].is_number() ? num(std::abs(v - live[k].get<double>()))
                                                       : nlohmann::json();
      };
      j["agreement"] = {{"zeta_hat", diff("zeta_hat", out.measured.figures.zeta_hat)},
                        {"freq_ratio", diff("freq_ratio", out.measured.figures.freq_ratio)}};
    }
  }
  j["live_measured"] = live;
  j["live_timing"] = live_timing;
  j["lcm"] = summary.is_object() && summary.contains("lcm") ? summary["lcm"] : nlohmann::json();
  if (run && run->status != "end")
    j["log"]["note"] = "no end message: the recording stopped before the run ended";
  out.json = std::move(j);
  return out;
}

}  // namespace hybridsim
