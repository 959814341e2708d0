#include "hybridsim/realtime/timing_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

namespace hybridsim {

LatencyHistogram::LatencyHistogram()
    : min_(std::numeric_limits<double>::infinity()), max_(-std::numeric_limits<double>::infinity()) {
  for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
}

int LatencyHistogram::bin_of(double us) {
  if (!(us > kFirst)) return 0;
  static const double inv_log_ratio = 1.0 / std::log(kRatio);
  const double b = std::ceil(std::log(us / kFirst) * inv_log_ratio);
  return b >= kBins - 1 ? kBins - 1 : static_cast<int>(b);
}

double LatencyHistogram::upper_edge(int bin) { return kFirst * std::pow(kRatio, bin); }

void LatencyHistogram::add(double us) {
  if (std::isnan(us)) return;
  auto& b = bins_[static_cast<std::size_t>(bin_of(us))];
  // One writer: load + store is enough (and cheaper than a locked read-modify-write).
  b.store(b.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  sum_.store(sum_.load(std::memory_order_relaxed) + us, std::memory_order_relaxed);
  if (us < min_.load(std::memory_order_relaxed)) min_.store(us, std::memory_order_relaxed);
  if (us > max_.load(std::memory_order_relaxed)) max_.store(us, std::memory_order_relaxed);
  count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

double LatencyHistogram::percentile(double q) const {
  std::uint64_t total = 0;
  for (const auto& b : bins_) total += b.load(std::memory_order_relaxed);
  if (total == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::max(1.0, std::ceil(q * static_cast<double>(total))));
  std::uint64_t seen = 0;
  const double lo = min_.load(std::memory_order_relaxed), hi = max_.load(std::memory_order_relaxed);
  for (int i = 0; i < kBins; ++i) {
    seen += bins_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
    if (seen >= rank) return i == kBins - 1 ? hi : std::clamp(upper_edge(i), std::min(lo, hi), hi);
  }
  return hi;
}

LatencySummary LatencyHistogram::summary() const {
  LatencySummary s;
  s.count = count();
  if (s.count == 0) return s;
  s.min = min_.load(std::memory_order_relaxed);
  s.max = max_.load(std::memory_order_relaxed);
  s.mean = sum_.load(std::memory_order_relaxed) / static_cast<double>(s.count);
  s.p50 = percentile(0.5);
  s.p99 = percentile(0.99);
  s.p999 = percentile(0.999);
  // Coarse 1-2-5 bins: fine bin i goes to the first coarse edge >= its upper edge.
  std::vector<double> edges;
  for (double d = 0.1; d < 1e10; d *= 10)
    for (double m : {1.0, 2.0, 5.0}) edges.push_back(d * m);
  std::vector<std::uint64_t> counts(edges.size() + 1, 0);
  for (int i = 0; i < kBins; ++i) {
    const auto c = bins_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
    if (!c) continue;
    const double e = upper_edge(i) * (1 - 1e-12);
    const auto k = static_cast<std::size_t>(std::lower_bound(edges.begin(), edges.end(), e) - edges.begin());
    counts[k] += c;
  }
  for (std::size_t k = 0; k < counts.size(); ++k)
    if (counts[k])
      s.histogram.emplace_back(k < edges.size() ? edges[k] : std::numeric_limits<double>::infinity(),
                               counts[k]);
  return s;
}

nlohmann::json latency_json(const LatencySummary& s) {
  nlohmann::json h = nlohmann::json::array();
  for (const auto& [edge, c] : s.histogram)
    h.push_back(
        {{"le_us", std::isfinite(edge) ? nlohmann::json(edge) : nlohmann::json("inf")}, {"count", c}});
  return {{"count", s.count}, {"min", s.min},   {"mean", s.mean}, {"p50", s.p50},
          {"p99", s.p99},     {"p999", s.p999}, {"max", s.max},   {"histogram", h}};
}

nlohmann::json timing_json(const TimingReport& t) {
  return {{"clock", clock_name(t.clock)},
          {"sample_at", t.sample_at},
          {"overrun_policy", t.overrun_policy},
          {"frame_s", t.frame_s},
          {"startup_grace", t.startup_grace},
          {"frames", t.frames},
          {"frames_computed", t.frames_computed},
          {"overruns", t.overruns},
          {"slips", t.slips},
          {"dac_holds", t.dac_holds},
          {"grace_overruns", t.grace_overruns},
          {"grace_slips", t.grace_slips},
          {"max_overrun_us", t.max_overrun_us},
          {"wake_latency_us", latency_json(t.wake_latency_us)},
          {"compute_us", latency_json(t.compute_us)},
          {"sample_to_dac_us", latency_json(t.sample_to_dac_us)},
          {"analog_lag_us", latency_json(t.analog_lag_us)},
          {"wall_s", t.wall_s},
          {"policy", t.policy},
          {"rt_priority", t.rt_priority},
          {"cpu", t.cpu},
          {"analog_cpu", t.analog_cpu},
          {"memory_locked", t.memory_locked},
          {"timer_slack_min", t.timer_slack_min},
          {"warnings", t.warnings},
          {"stopped_by_signal", t.stopped_by_signal},
          {"stopped_by_overrun", t.stopped_by_overrun}};
}

namespace {
std::string line(const char* name, const LatencySummary& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "    %-17s p50 %9.1f  p99 %9.1f  p99.9 %9.1f  max %9.1f us  (%llu)\n", name,
                s.p50, s.p99, s.p999, s.max, static_cast<unsigned long long>(s.count));
  return buf;
}
}  // namespace

std::string timing_text(const TimingReport& t) {
  char buf[512];
  std::string out;
  std::snprintf(buf, sizeof buf,
                "  real time: %s, priority %d%s%s%s%s, sampled at the %s instant, overrun policy %s\n",
                t.policy.c_str(), t.rt_priority, t.cpu >= 0 ? (", cpu " + std::to_string(t.cpu)).c_str() : "",
                t.analog_cpu >= 0 ? (", analog cpu " + std::to_string(t.analog_cpu)).c_str() : "",
                t.memory_locked ? ", memory locked" : "", t.timer_slack_min ? ", timer slack 1 ns" : "",
                t.sample_at == "wake" ? "wake-up" : "frame", t.overrun_policy.c_str());
  out += buf;
  const double pct = t.frames > t.startup_grace ? 100.0 * static_cast<double>(t.overruns) /
                                                      static_cast<double>(t.frames - t.startup_grace)
                                                : 0.0;
  std::snprintf(
      buf, sizeof buf,
      "  timing: %lld frames (%lld computed) in %.3f s wall: %lld overruns (%.3g%%), %lld slips, %lld DAC "
      "holds"
      "%s\n",
      static_cast<long long>(t.frames), static_cast<long long>(t.frames_computed), t.wall_s,
      static_cast<long long>(t.overruns), pct, static_cast<long long>(t.slips),
      static_cast<long long>(t.dac_holds),
      t.startup_grace ? (" (first " + std::to_string(t.startup_grace) + " frames not counted)").c_str() : "");
  out += buf;
  out += line("wake latency", t.wake_latency_us);
  out += line("compute", t.compute_us);
  out += line("sample to DAC", t.sample_to_dac_us);
  out += line("analog lag", t.analog_lag_us);
  if (t.overruns) {
    std::snprintf(buf, sizeof buf, "    latest result %.1f us past its deadline\n", t.max_overrun_us);
    out += buf;
  }
  if (t.overruns || t.slips)
    out +=
        "    warning: overruns and slips delay the DAC: the loop ran with more delay than the theory "
        "assumes\n";
  if (t.stopped_by_signal) out += "    stopped by a signal at a frame boundary\n";
  return out;
}

}  // namespace hybridsim
