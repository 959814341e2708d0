#include "hybridsim/lcm_log.hpp"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <new>
#include <numeric>
#include <stdexcept>

#include "hybridsim/errors.hpp"
#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"
#include "hybridsim/timing_stats.hpp"

namespace hybridsim {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint32_t kSync = 0xEDA1DA01u;
constexpr std::size_t kHeader = 4 + 8 + 8 + 4 + 4;  // sync, event number, timestamp, channel and data lengths
constexpr std::uint32_t kMaxChannel = 1024;         // LCM channels are far shorter

std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string offset_text(std::uint64_t o) { return "byte " + std::to_string(o); }

/// One decoded frame before ordering.
struct RawFrame {
  std::int64_t seq, frame;
  double t;
  FrameTiming timing;
  std::size_t nstates, nchannels, nfunctions;
  std::size_t first;  // index into the value pool
};

}  // namespace

LcmLog read_lcm_log(const std::string& path, const std::string& prefix) {
  LcmLog log;
  log.path = path;
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": " + std::strerror(errno));
  std::vector<unsigned char> buf((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  log.bytes = buf.size();
  if (buf.empty()) {
    log.problems.push_back({0, -1, "the file is empty"});
    return log;
  }
  const LcmChannels ch(prefix);
  std::vector<RawFrame> raw;
  std::vector<double> pool;

  auto add_frame = [&](std::int64_t seq, std::int64_t frame, double t, const FrameTiming& tm, std::size_t ns, std::size_t nc,
                       std::size_t nf, const std::vector<double>* parts[6]) {
    RawFrame r{seq, frame, t, tm, ns, nc, nf, pool.size()};
    for (int p = 0; p < 6; ++p) pool.insert(pool.end(), parts[p]->begin(), parts[p]->end());
    raw.push_back(r);
  };

  const std::size_t n = buf.size();
  std::size_t o = 0;
  std::int64_t index = 0;
  while (o < n) {
    // Find an event header at o; garbage is skipped up to the next sync word.
    if (n - o < 4 || be32(&buf[o]) != kSync) {
      std::size_t s = o + 1;
      while (s + 4 <= n && be32(&buf[s]) != kSync) ++s;
      if (s + 4 > n) {
        log.problems.push_back({o, -1, "bytes " + std::to_string(o) + " to " + std::to_string(n) + ": not an LCM event (" +
                                           std::to_string(n - o) + " bytes of garbage or a cut-off event at the end), skipped"});
        break;
      }
      log.problems.push_back({o, -1, "bytes " + std::to_string(o) + " to " + std::to_string(s) +
                                         ": not an LCM event (corrupt), skipped to the next event"});
      o = s;
    }
    if (n - o < kHeader) {
      log.problems.push_back({o, index, offset_text(o) + ": event " + std::to_string(index) + " is truncated (header cut off, " +
                                            std::to_string(n - o) + " of " + std::to_string(kHeader) + " bytes)"});
      break;
    }
    const std::uint32_t clen = be32(&buf[o + 20]), dlen = be32(&buf[o + 24]);
    const std::uint64_t need = kHeader + std::uint64_t{clen} + dlen;
    const bool sane_channel = clen > 0 && clen <= kMaxChannel;
    if (!sane_channel || need > n - o) {
      // Either a corrupt header (lengths make no sense, or another event starts inside) or
      // an event cut off at the end of the file.
      std::size_t s = o + 1;
      while (s + 4 <= n && be32(&buf[s]) != kSync) ++s;
      if (sane_channel && s + 4 > n) {
        log.problems.push_back({o, index, offset_text(o) + ": event " + std::to_string(index) + " is truncated (needs " +
                                              std::to_string(need) + " bytes, " + std::to_string(n - o) + " left)"});
        break;
      }
      log.problems.push_back({o, index, offset_text(o) + ": event " + std::to_string(index) + " has a corrupt header (channel " +
                                            std::to_string(clen) + " bytes, data " + std::to_string(dlen) +
                                            " bytes), skipped to the next event"});
      o = s;
      continue;
    }
    const std::string channel(reinterpret_cast<const char*>(&buf[o + kHeader]), clen);
    const unsigned char* data = &buf[o + kHeader + clen];
    const std::size_t at = o;
    o += need;
    const std::int64_t ev = index++;
    ++log.events;
    auto undecodable = [&](const char* type) {
      log.problems.push_back({at, ev, offset_text(at) + ": event " + std::to_string(ev) + " on " + channel +
                                          " does not decode as hybridsim." + type + " (corrupt or another type), skipped"});
    };
    // A corrupt length field makes the generated decode resize a vector past max_size
    // (std::length_error) or run out of memory: that is an undecodable event too.
    auto decodes = [&](auto& m) {
      try {
        return m.decode(data, 0, static_cast<int>(dlen)) >= 0;
      } catch (const std::length_error&) {
        return false;
      } catch (const std::bad_alloc&) {
        return false;
      }
    };
    if (channel == ch.frame) {
      frame_t m;
      if (!decodes(m)) {
        undecodable("frame_t");
        continue;
      }
      ++log.frame_messages;
      const std::vector<double>* parts[6] = {&m.state, &m.raw, &m.adc, &m.updated, &m.function_value, &m.dac};
      add_frame(m.seq, m.frame, m.t, FrameTiming{m.wall_time_ns, m.wake_latency_us, m.compute_us, m.overrun != 0, m.computed != 0},
                static_cast<std::size_t>(m.nstates), static_cast<std::size_t>(m.nchannels), static_cast<std::size_t>(m.nfunctions),
                parts);
    } else if (channel == ch.frames) {
      frame_batch_t m;
      if (!decodes(m) || m.count < 0) {
        undecodable("frame_batch_t");
        continue;
      }
      ++log.frame_messages;
      for (std::int32_t i = 0; i < m.count; ++i) {
        const std::vector<double>* parts[6] = {&m.state[i], &m.raw[i], &m.adc[i], &m.updated[i], &m.function_value[i], &m.dac[i]};
        add_frame(m.seq[i], m.frame[i], m.t[i],
                  FrameTiming{m.wall_time_ns[i], m.wake_latency_us[i], m.compute_us[i], m.overrun[i] != 0, m.computed[i] != 0},
                  static_cast<std::size_t>(m.nstates), static_cast<std::size_t>(m.nchannels),
                  static_cast<std::size_t>(m.nfunctions), parts);
      }
    } else if (channel == ch.run) {
      run_t m;
      if (!decodes(m)) {
        undecodable("run_t");
        continue;
      }
      if (!log.first_run) log.first_run = m;
      log.last_run = std::move(m);
    } else {
      ++log.other_events;
    }
  }

  // Order by sequence number, drop duplicates, check the shape and the gaps.
  std::vector<std::size_t> order(raw.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return raw[a].seq < raw[b].seq; });
  auto& F = log.frames;
  if (!raw.empty()) {
    F.nstates = raw[order[0]].nstates;
    F.nchannels = raw[order[0]].nchannels;
    F.nfunctions = raw[order[0]].nfunctions;
  }
  const std::size_t w = F.width();
  for (std::size_t idx : order) {
    const RawFrame& r = raw[idx];
    if (r.nstates != F.nstates || r.nchannels != F.nchannels || r.nfunctions != F.nfunctions) {
      log.mixed_shapes = true;
      continue;
    }
    if (!F.seq.empty() && r.seq == F.seq.back()) {
      ++log.duplicates;
      continue;
    }
    if (!F.seq.empty() && r.seq != F.seq.back() + 1) {
      log.gaps.push_back({F.seq.back(), r.seq - F.seq.back() - 1, F.frame.back(), r.frame});
      log.missing += r.seq - F.seq.back() - 1;
    }
    F.seq.push_back(r.seq);
    F.frame.push_back(r.frame);
    F.t.push_back(r.t);
    F.timing.push_back(r.timing);
    F.values.insert(F.values.end(), pool.begin() + static_cast<std::ptrdiff_t>(r.first),
                    pool.begin() + static_cast<std::ptrdiff_t>(r.first + w));
  }
  if (!F.seq.empty() && F.seq.front() > 0) {
    log.gaps.insert(log.gaps.begin(), SeqGap{-1, F.seq.front(), -1, F.frame.front()});
    log.missing += F.seq.front();
  }
  // Frames published at the end but not in the log: the end message knows how many were offered.
  if (log.last_run && log.last_run->status == "end" && !log.last_run->summary_json.empty()) {
    const auto s = nlohmann::json::parse(log.last_run->summary_json, nullptr, false);
    if (s.is_object() && s.contains("lcm") && s["lcm"].is_object() && s["lcm"].contains("frames_offered")) {
      const std::int64_t offered = s["lcm"]["frames_offered"].get<std::int64_t>();
      const std::int64_t last = F.seq.empty() ? -1 : F.seq.back();
      if (offered > last + 1) {
        log.gaps.push_back({last, offered - last - 1, F.frame.empty() ? -1 : F.frame.back(), -1});
        log.missing += offered - last - 1;
      }
    }
  }
  return log;
}

LogAnalysis analyze_lcm_log(const LcmLog& log) {
  LogAnalysis out;
  const auto& F = log.frames;
  nlohmann::json j;

  nlohmann::json problems = nlohmann::json::array();
  for (const auto& p : log.problems)
    problems.push_back({{"offset", p.offset}, {"event", p.event >= 0 ? nlohmann::json(p.event) : nlohmann::json()}, {"what", p.what}});
  nlohmann::json gaps = nlohmann::json::array();
  for (const auto& g : log.gaps)
    gaps.push_back({{"after_seq", g.after_seq >= 0 ? nlohmann::json(g.after_seq) : nlohmann::json()},
                    {"missing", g.missing},
                    {"frame_before", g.frame_before >= 0 ? nlohmann::json(g.frame_before) : nlohmann::json()},
                    {"frame_after", g.frame_after >= 0 ? nlohmann::json(g.frame_after) : nlohmann::json()}});
  j["log"] = {{"path", log.path},
              {"bytes", log.bytes},
              {"events", log.events},
              {"frame_messages", log.frame_messages},
              {"other_events", log.other_events},
              {"run_messages", log.last_run ? nlohmann::json(log.last_run->seq + 1) : nlohmann::json(0)},
              {"end_message", log.last_run && log.last_run->status == "end"},
              {"frames", F.size()},
              {"first_frame", F.size() ? nlohmann::json(F.frame.front()) : nlohmann::json()},
              {"last_frame", F.size() ? nlohmann::json(F.frame.back()) : nlohmann::json()},
              {"missing", log.missing},
              {"gaps", gaps},
              {"duplicates", log.duplicates},
              {"mixed_shapes", log.mixed_shapes},
              {"problems", problems}};

  const run_t* run = log.last_run ? &*log.last_run : nullptr;
  nlohmann::json summary;
  if (run && !run->summary_json.empty()) summary = nlohmann::json::parse(run->summary_json, nullptr, false);
  if (summary.is_discarded()) summary = nlohmann::json();
  j["config"] = run ? nlohmann::json::parse(run->config_json, nullptr, false) : nlohmann::json();
  if (j["config"].is_discarded()) j["config"] = nullptr;
  j["run"] = run ? nlohmann::json{{"status", run->status},
                                  {"clock", run->clock},
                                  {"frame_s", run->frame_s},
                                  {"frames_total", run->frames_total},
                                  {"frames_done", run->frames_done},
                                  {"completed", run->completed},
                                  {"publish_every", run->publish_every},
                                  {"batch", run->batch}}
                 : nlohmann::json();

  // Timing of the logged frames, counted as the real-time runner counts (timing_stats.hpp):
  // computed frames from the startup grace on, in frame order.
  const nlohmann::json live_timing = summary.is_object() && summary.contains("timing") ? summary["timing"] : nlohmann::json();
  if (run && run->clock == "realtime") {
    std::int64_t grace = 0;
    if (live_timing.is_object() && live_timing.contains("startup_grace") && live_timing["startup_grace"].is_number())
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
          same = same && live_timing.contains(k) && live_timing[k].is_object() && live_timing[k].contains(q) &&
                 live_timing[k][q] == j["timing"][k][q];
      for (const char* k : {"overruns", "slips"}) same = same && live_timing.contains(k) && live_timing[k] == j["timing"][k];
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
    const double range = j["config"].is_object() ? j["config"].value("adc_range", kNaN) : kNaN;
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
    const std::int64_t expected = (frames_done + every - 1) / every;
    out.measured_whole = has_end && F.frame[best] == 0 && static_cast<std::int64_t>(best_len) == expected;
    Measurement m = measure(y, run->frame_s * every, run->a, run->zeta);
    // As the live run does (run_command): a run that stopped early is divergent, and the
    // frame its channels left the ADC range is reported.
    const bool completed = has_end ? run->completed : true;
    if (m.diverged_frame >= 0) m.diverged_frame = F.frame[best] + m.diverged_frame * every;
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
        return live.contains(k) && live[k].is_number() ? num(std::abs(v - live[k].get<double>())) : nlohmann::json();
      };
      j["agreement"] = {{"zeta_hat", diff("zeta_hat", out.measured.figures.zeta_hat)},
                        {"freq_ratio", diff("freq_ratio", out.measured.figures.freq_ratio)}};
    }
  }
  j["live_measured"] = live;
  j["live_timing"] = live_timing;
  j["lcm"] = summary.is_object() && summary.contains("lcm") ? summary["lcm"] : nlohmann::json();
  if (run && run->status != "end") j["log"]["note"] = "no end message: the recording stopped before the run ended";
  out.json = std::move(j);
  return out;
}

void write_frames_csv(const LcmLog& log, const std::string& path) {
  std::FILE* f = path == "-" ? stdout : std::fopen(path.c_str(), "w");
  if (!f) throw InputError("--csv: " + path + ": " + std::strerror(errno));
  const auto& F = log.frames;
  nlohmann::json config;
  if (log.last_run) config = nlohmann::json::parse(log.last_run->config_json, nullptr, false);
  if (!config.is_object()) config = nlohmann::json::object();
  std::vector<std::string> states, channels, functions;
  if (config.contains("states"))
    for (const auto& s : config["states"]) states.push_back(s.value("name", ""));
  if (config.contains("channels"))
    for (const auto& c : config["channels"]) channels.push_back(c.is_string() ? c.get<std::string>() : "");
  if (config.contains("functions"))
    for (const auto& fn : config["functions"]) functions.push_back(fn.value("name", ""));
  std::string header = "frame,t";
  for (std::size_t i = 0; i < F.nstates; ++i) {
    if (i < states.size())
      header += "," + states[i];
    else if (i - states.size() < channels.size())
      header += ",w_" + channels[i - states.size()];  // filtered-differentiator states
    else
      header += ",x" + std::to_string(i);
  }
  auto chname = [&](std::size_t k) { return k < channels.size() ? channels[k] : "ch" + std::to_string(k); };
  auto fnname = [&](std::size_t k) { return k < functions.size() ? functions[k] : "F" + std::to_string(k); };
  for (std::size_t k = 0; k < F.nchannels; ++k) header += "," + chname(k) + "_raw," + chname(k) + "_adc," + chname(k) + "_upd";
  for (std::size_t k = 0; k < F.nfunctions; ++k) header += "," + fnname(k);
  if (F.nfunctions == 1)
    header += ",dac";
  else
    for (std::size_t k = 0; k < F.nfunctions; ++k) header += ",dac_" + fnname(k);
  header += ",seq,wall_time_ns,wake_latency_us,compute_us,overrun\n";
  std::fputs(header.c_str(), f);
  std::vector<char> line(64 * (F.width() + 8));
  for (std::size_t i = 0; i < F.size(); ++i) {
    char* p = line.data();
    char* end = p + line.size();
    auto put = [&](double v) {
      p = std::to_chars(p, end, v).ptr;
      *p++ = ',';
    };
    auto puti = [&](std::int64_t v) {
      p = std::to_chars(p, end, v).ptr;
      *p++ = ',';
    };
    const double* r = F.row(i);
    puti(F.frame[i]);
    put(F.t[i]);
    for (std::size_t k = 0; k < F.nstates; ++k) put(r[k]);
    const double* raw = r + F.nstates;
    const double* adc = raw + F.nchannels;
    const double* upd = adc + F.nchannels;
    for (std::size_t k = 0; k < F.nchannels; ++k) put(raw[k]), put(adc[k]), put(upd[k]);
    const double* fn = upd + F.nchannels;
    for (std::size_t k = 0; k < 2 * F.nfunctions; ++k) put(fn[k]);
    puti(F.seq[i]);
    puti(F.timing[i].wall_time_ns);
    put(F.timing[i].wake_latency_us);
    put(F.timing[i].compute_us);
    puti(F.timing[i].overrun ? 1 : 0);
    p[-1] = '\n';
    std::fwrite(line.data(), 1, static_cast<std::size_t>(p - line.data()), f);
  }
  const bool bad = std::fflush(f) != 0 || std::ferror(f);
  if (f != stdout) std::fclose(f);
  if (bad) throw RunError("--csv: " + path + ": write failed");
}

}  // namespace hybridsim
