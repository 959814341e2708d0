// The publisher's run message (hybridsim.run_t) and its summary "lcm" part.
#include <cmath>
#include <limits>

#include "hybridsim/run_t.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"

#include <lcm/lcm-cpp.hpp>

namespace hybridsim {

namespace {
const double kNoFigure = std::numeric_limits<double>::quiet_NaN();
}  // namespace

RunOutcome RunOutcome::of(const RunStats& stats, const Measurement& m, const TheoryResult& t) {
  // The same figures, and the same NaN where the summary JSON has null (measured_json,
  // theory_exact_json).
  auto finite = [](double v) { return std::isfinite(v) ? v : kNoFigure; };
  RunOutcome o;
  o.completed = stats.completed;
  o.frames = stats.frames;
  o.measured_ok = m.ok;
  if (m.ok) o.zeta_hat = finite(m.figures.zeta_hat);
  if (m.ok && m.oscillatory) o.freq_ratio = finite(m.figures.freq_ratio);
  if (t.principal >= 0) o.theory_zeta_hat = finite(t.figures.zeta_hat);
  if (t.principal >= 0 && t.oscillatory) o.theory_freq_ratio = finite(t.figures.freq_ratio);
  return o;
}

void LcmPublisher::publish_run(const char* status, const nlohmann::json* summary, const RunOutcome* outcome) {
  run_t m;
  m.seq = run_messages_;
  m.wall_time_ns = wall_time_now_ns();
  m.status = status;
  m.loop = loop_name_;
  m.clock = clock_name(settings_.clock);
  m.frame_s = frame_s_;
  m.a = a_;
  m.zeta = zeta_;
  m.frames_total = frames_total_;
  m.frames_done = frames_done_.load(std::memory_order_relaxed);
  m.completed = false;
  m.publish_every = settings_.publish_every;
  m.batch = batch_;
  m.frames_published = published_;
  m.frames_dropped = dropped_.load(std::memory_order_relaxed);
  m.messages = messages_;
  m.publish_errors = errors_;
  m.measured_ok = false;
  m.zeta_hat = m.freq_ratio = m.theory_zeta_hat = m.theory_freq_ratio = kNoFigure;
  auto fig = [](const LatencyHistogram& h, double q) {
    return h.count() ? (q >= 1 ? h.max() : h.percentile(q)) : kNoFigure;
  };
  m.wake_latency_p50_us = fig(*wake_hist_, 0.5);
  m.wake_latency_p99_us = fig(*wake_hist_, 0.99);
  m.wake_latency_max_us = fig(*wake_hist_, 1);
  m.compute_p50_us = fig(*compute_hist_, 0.5);
  m.compute_p99_us = fig(*compute_hist_, 0.99);
  m.compute_max_us = fig(*compute_hist_, 1);
  m.overruns = overruns_;
  m.config_json = config_text_;
  if (outcome) {
    m.completed = outcome->completed;
    m.frames_done = outcome->frames;
    m.measured_ok = outcome->measured_ok;
    m.zeta_hat = outcome->zeta_hat;
    m.freq_ratio = outcome->freq_ratio;
    m.theory_zeta_hat = outcome->theory_zeta_hat;
    m.theory_freq_ratio = outcome->theory_freq_ratio;
  }
  if (summary && summary->is_object()) {
    nlohmann::json s = *summary;
    s["lcm"] = lcm_json_now();
    m.summary_json = s.dump();
  }
  if (lcm_->publish(channels_.run, &m) < 0)
    ++errors_;
  else if (!log_path_.empty())
    count_logged(channels_.run, static_cast<unsigned>(m.getEncodedSize()));
  ++run_messages_;
}

nlohmann::json LcmPublisher::lcm_json_now() const {
  return {
      {"enabled", true},
      {"url", url_},
      {"channels", {{"frame", batch_ == 1 ? channels_.frame : channels_.frames}, {"run", channels_.run}}},
      {"publish_every", settings_.publish_every},
      {"batch", batch_},
      {"queue_frames", queue_.capacity()},
      {"blocking", settings_.block_when_full},
      {"publisher_period_s", lcm_publisher_period_s(settings_, frame_s_, batch_)},
      {"publisher_nice", settings_.clock == Clock::Realtime ? settings_.publisher_nice : 0},
      {"frames_offered", offered_.load(std::memory_order_relaxed)},
      {"frames_published", published_},
      {"frames_dropped", dropped_.load(std::memory_order_relaxed)},
      {"messages", messages_},
      {"run_messages", run_messages_},
      {"publish_errors", errors_},
      {"log", log_path_.empty() ? nlohmann::json()
                                : nlohmann::json{{"path", log_path_},
                                                 {"bytes_sent", log_bytes_},
                                                 {"bytes_in_file", log_in_file_},
                                                 {"error", log_error_.empty() ? nlohmann::json()
                                                                              : nlohmann::json(log_error_)}}},
      {"queue_high_water", high_water_}};
}

}  // namespace hybridsim
