// read_lcm_log (lcm_log.hpp): an LCM log scanned event by event, its hybridsim frames ordered and checked.
#include "hybridsim/telemetry/lcm_log.hpp"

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
#include <utility>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/input_file.hpp"
#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"
#include "hybridsim/realtime/timing_stats.hpp"

namespace hybridsim {

namespace {

constexpr std::uint32_t kSync = 0xEDA1DA01u;
constexpr std::size_t kHeader = 4 + 8 + 8 + 4 + 4;  // sync, event number, timestamp, channel and data lengths
constexpr std::uint32_t kMaxChannel = 1024;         // LCM channels are far shorter

std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

std::int16_t be16(const unsigned char* p) {
  return static_cast<std::int16_t>((std::uint16_t{p[0]} << 8) | p[1]);
}

// LCM's generated decoders resize every array to the size the message claims before
// reading it: a negative size throws, a huge one allocates gigabytes for a 100-byte
// event. So the sizes are read first and checked against the bytes the event has.
constexpr std::size_t kFingerprint = 8;

/// Whether a frame_t of `len` bytes holds the arrays its sizes promise.
bool frame_fits(const unsigned char* d, std::size_t len) {
  std::size_t pos = kFingerprint + 6 * 8 + 2;   // seq .. compute_us, overrun, computed
  for (const std::size_t arrays : {1, 3, 2}) {  // state; raw, adc, updated; function_value, dac
    if (len < pos + 2) return false;
    const std::int16_t size = be16(d + pos);
    if (size < 0) return false;
    pos += 2 + arrays * 8 * static_cast<std::size_t>(size);
  }
  return pos <= len;
}

/// Whether a frame_batch_t of `len` bytes holds the arrays its count and sizes promise.
bool batch_fits(const unsigned char* d, std::size_t len) {
  const std::size_t head = kFingerprint + 8 + 4 + 3 * 2;  // batch_seq, count, nstates, nchannels, nfunctions
  if (len < head) return false;
  const auto count = static_cast<std::int32_t>(be32(d + kFingerprint + 8));
  const std::int16_t ns = be16(d + kFingerprint + 12), nc = be16(d + kFingerprint + 14),
                     nf = be16(d + kFingerprint + 16);
  if (count < 0 || ns < 0 || nc < 0 || nf < 0) return false;
  // Per frame: 6 eight-byte scalars, 2 booleans, the value rows. At most 2^31 * 2^22: no overflow.
  const std::uint64_t per =
      6 * 8 + 2 + 8 * (std::uint64_t(ns) + 3 * std::uint64_t(nc) + 2 * std::uint64_t(nf));
  return head + std::uint64_t(count) * per <= len;
}

/// Whether a run_t of `len` bytes holds its five strings, each a 32-bit length (its NUL
/// included) and that many bytes. LCM's decoder computes length - 1 in int (INT_MIN
/// overflows) and assigns that many characters (0 throws length_error). The layout is
/// lcm/run_t.lcm's; a valid message that stopped fitting would fail the LcmAnalyze tests.
bool run_fits(const unsigned char* d, std::size_t len) {
  std::size_t pos = kFingerprint + 8 + 8;  // seq, wall_time_ns
  auto string_fits = [&] {
    if (len < pos + 4) return false;
    const auto n = static_cast<std::int32_t>(be32(d + pos));
    pos += 4;
    if (n < 1 || static_cast<std::size_t>(n) > len - pos) return false;
    pos += static_cast<std::size_t>(n);
    return true;
  };
  if (!string_fits() || !string_fits() || !string_fits()) return false;  // status, loop, clock
  pos += 3 * 8 + 2 * 8 + 1 + 2 * 4 + 4 * 8 + 1 + 4 * 8 + 6 * 8 + 8;      // frame_s .. overruns
  return string_fits() && string_fits();                                 // config_json, summary_json
}

/// Decodes `m` from the event's data; false when it does not decode. The sizes were
/// checked first (*_fits); a length_error from the decoder would still be damage, not a
/// reason to stop the analysis.
template <class M>
bool decode(M& m, const unsigned char* data, std::uint32_t len) {
  try {
    return m.decode(data, 0, static_cast<int>(len)) >= 0;
  } catch (const std::length_error&) {
    return false;
  } catch (const std::bad_alloc&) {
    return false;
  }
}

/// A frame's numbering is possible: a sequence number counts published frames, so
/// 0 <= seq <= frame, and below the frames offered when the end message says how many.
bool plausible(std::int64_t seq, std::int64_t frame, std::int64_t offered) {
  return seq >= 0 && frame >= seq && (offered < 0 || seq < offered);
}

/// frames_offered from the end message's summary JSON, -1 when it does not say.
std::int64_t frames_offered(const std::optional<run_t>& last_run) {
  if (!last_run || last_run->status != "end" || last_run->summary_json.empty()) return -1;
  const auto s = nlohmann::json::parse(last_run->summary_json, nullptr, false);
  if (!s.is_object()) return -1;
  const auto lcm = s.find("lcm");
  if (lcm == s.end() || !lcm->is_object()) return -1;
  const auto v = lcm->find("frames_offered");
  if (v == lcm->end() || !v->is_number_integer()) return -1;
  const auto offered = v->get<std::int64_t>();
  return offered >= 0 ? offered : -1;
}

/// What makes a run message impossible ("" when nothing does): a damaged field would be
/// believed ("completed" with frames_done INT64_MIN; a frame time of 0 in the measurement).
std::string impossible_run(const run_t& m) {
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  if (!(std::isfinite(m.frame_s) && m.frame_s > 0))
    return "frame_s " + num(m.frame_s) + " (a frame time is > 0)";
  if (m.frames_done < 0) return "frames_done " + std::to_string(m.frames_done) + " (a count is >= 0)";
  if (m.frames_total < 0) return "frames_total " + std::to_string(m.frames_total) + " (a count is >= 0)";
  if (m.publish_every < 1) return "publish_every " + std::to_string(m.publish_every) + " (it is >= 1)";
  for (const auto& [name, v] : {std::pair<const char*, double>{"a", m.a}, {"zeta", m.zeta}})
    if (std::isinf(v)) return std::string(name) + " " + num(v) + " (NaN when not known, else finite)";
  return "";
}

/// "raw[0]": the message field and index of the i-th value of a packed row.
std::string part_name(const FrameLayout& L, std::size_t i) {
  static const char* const names[FrameLayout::kParts] = {"state",          "raw", "adc", "updated",
                                                         "function_value", "dac"};
  int p = FrameLayout::State;
  while (p + 1 < FrameLayout::kParts && i >= L.offset(static_cast<FrameLayout::Part>(p + 1))) ++p;
  return std::string(names[p]) + "[" + std::to_string(i - L.offset(static_cast<FrameLayout::Part>(p))) + "]";
}

/// Beyond this a value cannot come from a run: its square overflows, and the emulator's
/// divergence bound stops a run long before (measurement.hpp).
constexpr double kMaxLoggedValue = 1e150;

std::string offset_text(std::uint64_t o) { return "byte " + std::to_string(o); }

/// Lists a problem, the first LcmLog::kListedProblems of them; the others are counted
/// (problems_unlisted) and named in one last problem at the end of the parse.
void add_problem(LcmLog& log, LogProblem p) {
  if (log.problems.size() < LcmLog::kListedProblems)
    log.problems.push_back(std::move(p));
  else
    ++log.problems_unlisted;
}

/// One decoded frame before ordering.
struct RawFrame {
  std::int64_t seq, frame;
  double t;
  FrameTiming timing;
  FrameLayout layout;
  std::size_t first;  // index into the value pool
};

}  // namespace

LcmLog read_lcm_log(const std::string& path, const std::string& prefix, const std::atomic<bool>* stop) {
  return parse_lcm_log(read_input_file(path, "recording", InputCaps::kRecording), path, prefix, stop);
}

LcmLog read_run_log(const std::string& path, const std::string& prefix, const std::atomic<bool>* stop) {
  LcmLog log = read_lcm_log(path, prefix, stop);
  if (log.stopped) return log;  // what was read is the caller's, whatever it holds
  if (log.events == 0 && log.bytes > 0)
    throw InputError(path + ": not an LCM log (no event found: " +
                     (log.problems.empty() ? "?" : log.problems.front().what) + ")");
  if (!log.last_run && log.frames.size() == 0)
    throw InputError(path + ": no hybridsim messages on " + prefix + "_* (see --lcm-channel)");
  return log;
}

LcmLog parse_lcm_log(std::string_view bytes, const std::string& path, const std::string& prefix,
                     const std::atomic<bool>* stop) {
  LcmLog log;
  log.path = path;
  if (bytes.size() > InputCaps::kRecording)
    throw InputError(path + ": recording is " + std::to_string(bytes.size()) +
                     " bytes, over the cap for a recording");
  const auto* buf = reinterpret_cast<const unsigned char*>(bytes.data());
  log.bytes = bytes.size();
  if (bytes.empty()) {
    add_problem(log, {0, -1, "the file is empty"});
    return log;
  }
  const LcmChannels ch(prefix);
  std::vector<RawFrame> raw;
  std::vector<double> pool;

  auto add_frame = [&](std::int64_t seq, std::int64_t frame, double t, const FrameTiming& tm, std::size_t ns,
                       std::size_t nc, std::size_t nf,
                       const std::vector<double>* parts[FrameLayout::kParts]) {
    RawFrame r{seq, frame, t, tm, {ns, nc, nf}, pool.size()};
    for (int p = 0; p < FrameLayout::kParts; ++p) pool.insert(pool.end(), parts[p]->begin(), parts[p]->end());
    raw.push_back(r);
  };

  const std::size_t n = bytes.size();
  std::size_t o = 0;
  std::int64_t index = 0;
  // Damage is reported by runs: the bytes skipped between two whole events (garbage,
  // corrupt headers) are one problem however many sync words they hold. One problem per
  // sync word made a 32 MB file of them 8M problems, 1.6 GB and 14 s (issue 26, item 2).
  struct Damage {
    bool open = false;
    std::size_t from = 0, to = 0;
    std::int64_t headers = 0;  // corrupt event headers inside
    std::size_t first_header = 0;
    std::uint32_t clen = 0, dlen = 0;
  } dmg;
  auto skipped = [&](std::size_t from, std::size_t to) {
    if (!dmg.open) dmg = Damage{true, from, to, 0, 0, 0, 0};
    dmg.to = to;
  };
  auto corrupt_header = [&](std::size_t at, std::size_t next, std::uint32_t clen, std::uint32_t dlen) {
    skipped(at, next);
    if (dmg.headers++ == 0) dmg.first_header = at, dmg.clen = clen, dmg.dlen = dlen;
  };
  // at_end: the run reaches the end of the file (no event after it).
  auto close_damage = [&](bool at_end) {
    if (!dmg.open) return;
    dmg.open = false;
    const std::string span = "bytes " + std::to_string(dmg.from) + " to " + std::to_string(dmg.to);
    const std::string then = at_end ? ", skipped" : ", skipped to the next event";
    const std::string header =
        "channel " + std::to_string(dmg.clen) + " bytes, data " + std::to_string(dmg.dlen) + " bytes";
    if (dmg.headers == 0)
      add_problem(log, {dmg.from, -1,
                        span + ": not an LCM event (" +
                            (at_end ? std::to_string(dmg.to - dmg.from) +
                                          " bytes of garbage or a cut-off event at the end"
                                    : std::string("corrupt")) +
                            ")" + then});
    else if (dmg.headers == 1 && dmg.first_header == dmg.from && !at_end)
      add_problem(log, {dmg.from, index,
                        offset_text(dmg.from) + ": event " + std::to_string(index) +
                            " has a corrupt header (" + header + ")" + then});
    else
      add_problem(log, {dmg.from, index,
                        span + ": damaged (" + std::to_string(dmg.headers) + " corrupt event header" +
                            (dmg.headers == 1 ? "" : "s") + ", the first at byte " +
                            std::to_string(dmg.first_header) + ": " + header + ")" + then});
  };
  std::int64_t loops = 0;
  while (o < n) {
    // A look at the stop flag every 4096 steps: microseconds apart, even on damage.
    if (stop && (++loops & 4095) == 0 && stop->load(std::memory_order_relaxed)) {
      close_damage(false);
      log.stopped = true;
      log.stopped_at = o;
      add_problem(log, {o, index,
                        "reading stopped by a signal at byte " + std::to_string(o) + " of " +
                            std::to_string(n) + ": the rest of the log was not read"});
      break;
    }
    // Find an event header at o; garbage is skipped up to the next sync word.
    if (n - o < 4 || be32(&buf[o]) != kSync) {
      std::size_t s = o + 1;
      while (s + 4 <= n && be32(&buf[s]) != kSync) ++s;
      if (s + 4 > n) {
        skipped(o, n);
        break;
      }
      skipped(o, s);
      o = s;
    }
    if (n - o < kHeader) {
      if (dmg.open) {  // the last bytes of a damaged run, not an event of their own
        skipped(o, n);
        break;
      }
      add_problem(log,
                  {o, index,
                   offset_text(o) + ": event " + std::to_string(index) + " is truncated (header cut off, " +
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
        close_damage(false);
        add_problem(log, {o, index,
                          offset_text(o) + ": event " + std::to_string(index) + " is truncated (needs " +
                              std::to_string(need) + " bytes, " + std::to_string(n - o) + " left)"});
        break;
      }
      corrupt_header(o, std::min(s, n), clen, dlen);
      o = s;
      continue;
    }
    close_damage(false);
    const std::string channel(reinterpret_cast<const char*>(&buf[o + kHeader]), clen);
    const unsigned char* data = &buf[o + kHeader + clen];
    const std::size_t at = o;
    o += need;
    const std::int64_t ev = index++;
    ++log.events;
    auto undecodable = [&](const char* type) {
      add_problem(log, {at, ev,
                        offset_text(at) + ": event " + std::to_string(ev) + " on " + channel +
                            " does not decode as hybridsim." + type + " (corrupt or another type), skipped"});
    };
    if (channel == ch.frame) {
      frame_t m;
      if (!frame_fits(data, dlen) || !decode(m, data, dlen)) {
        undecodable("frame_t");
        continue;
      }
      ++log.frame_messages;
      const std::vector<double>* parts[FrameLayout::kParts] = {&m.state,          &m.raw, &m.adc, &m.updated,
                                                               &m.function_value, &m.dac};
      add_frame(m.seq, m.frame, m.t,
                FrameTiming{.wall_time_ns = m.wall_time_ns,
                            .wake_latency_us = m.wake_latency_us,
                            .compute_us = m.compute_us,
                            .overrun = m.overrun != 0,
                            .computed = m.computed != 0},
                static_cast<std::size_t>(m.nstates), static_cast<std::size_t>(m.nchannels),
                static_cast<std::size_t>(m.nfunctions), parts);
    } else if (channel == ch.frames) {
      frame_batch_t m;
      if (!batch_fits(data, dlen) || !decode(m, data, dlen)) {
        undecodable("frame_batch_t");
        continue;
      }
      ++log.frame_messages;
      for (std::int32_t i = 0; i < m.count; ++i) {
        const std::vector<double>* parts[FrameLayout::kParts] = {
            &m.state[i], &m.raw[i], &m.adc[i], &m.updated[i], &m.function_value[i], &m.dac[i]};
        add_frame(m.seq[i], m.frame[i], m.t[i],
                  FrameTiming{.wall_time_ns = m.wall_time_ns[i],
                              .wake_latency_us = m.wake_latency_us[i],
                              .compute_us = m.compute_us[i],
                              .overrun = m.overrun[i] != 0,
                              .computed = m.computed[i] != 0},
                  static_cast<std::size_t>(m.nstates), static_cast<std::size_t>(m.nchannels),
                  static_cast<std::size_t>(m.nfunctions), parts);
      }
    } else if (channel == ch.run) {
      run_t m;
      if (!run_fits(data, dlen) || !decode(m, data, dlen)) {
        undecodable("run_t");
        continue;
      }
      if (const std::string why = impossible_run(m); !why.empty()) {
        add_problem(log, {at, ev,
                          offset_text(at) + ": event " + std::to_string(ev) + " on " + channel +
                              ": a run message with " + why + ", skipped"});
        continue;
      }
      if (!log.first_run) log.first_run = m;
      log.clock = parse_clock(m.clock);
      log.last_run = std::move(m);
    } else {
      ++log.other_events;
    }
  }

  close_damage(true);

  // Frames whose numbering cannot be right are damaged: they are reported and left out,
  // so that one corrupt sequence number cannot claim billions of missing frames.
  const std::int64_t offered = frames_offered(log.last_run);
  std::vector<std::size_t> order;
  order.reserve(raw.size());
  std::int64_t damaged = 0;
  std::size_t first_damaged = 0;
  // A value no run produces (NaN, 1e308) is damage too, not a response that diverged.
  std::int64_t absurd = 0;
  std::size_t first_absurd = 0, absurd_at = 0;
  auto absurd_value = [&](const RawFrame& r, std::size_t& where) {
    where = 0;  // 0: t; k + 1: the k-th value of the frame's row
    if (!(std::abs(r.t) <= kMaxLoggedValue)) return true;
    for (std::size_t k = 0; k < r.layout.width(); ++k)
      if (!(std::abs(pool[r.first + k]) <= kMaxLoggedValue)) {
        where = k + 1;
        return true;
      }
    return false;
  };
  for (std::size_t i = 0; i < raw.size(); ++i) {
    std::size_t where = 0;
    if (!plausible(raw[i].seq, raw[i].frame, offered)) {
      if (damaged++ == 0) first_damaged = i;
    } else if (absurd_value(raw[i], where)) {
      if (absurd++ == 0) first_absurd = i, absurd_at = where;
    } else {
      order.push_back(i);
    }
  }
  if (absurd > 0) {
    const RawFrame& r = raw[first_absurd];
    char v[32];
    std::snprintf(v, sizeof v, "%.6g", absurd_at == 0 ? r.t : pool[r.first + absurd_at - 1]);
    add_problem(log, {0, -1,
                      std::to_string(absurd) + " frame" + (absurd == 1 ? "" : "s") +
                          " with a value no run produces (the first: seq " + std::to_string(r.seq) +
                          ", frame " + std::to_string(r.frame) + ", " +
                          (absurd_at == 0 ? std::string("t") : part_name(r.layout, absurd_at - 1)) + " = " +
                          v + "; a logged value is finite and at most 1e150 in magnitude), skipped"});
  }
  if (damaged > 0)
    add_problem(
        log,
        {0, -1,
         std::to_string(damaged) + " frame" + (damaged == 1 ? "" : "s") +
             " with impossible numbering (the first: seq " + std::to_string(raw[first_damaged].seq) +
             ", frame " + std::to_string(raw[first_damaged].frame) +
             "; a sequence number is at least 0, at most the frame index" +
             (offered >= 0 ? ", below the " + std::to_string(offered) + " frames offered" : std::string()) +
             "), skipped"});

  // Order by sequence number, drop duplicates, check the shape and the gaps.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return raw[a].seq < raw[b].seq; });
  auto& F = log.frames;
  if (!order.empty()) {  // raw may hold only damaged frames
    static_cast<FrameLayout&>(F) = raw[order[0]].layout;
  }
  const std::size_t w = F.width();
  std::int64_t conflicts = 0, conflict_seq = 0;
  std::pair<std::int64_t, std::int64_t> conflict_frames{0, 0};
  for (std::size_t idx : order) {
    const RawFrame& r = raw[idx];
    if (!r.layout.same_shape(F)) {
      log.mixed_shapes = true;
      continue;
    }
    if (!F.seq.empty() && r.seq == F.seq.back()) {
      // A copy of the kept frame is a duplicate (a message sent twice); another frame under
      // the same number is a second run in the log, not to be dropped in silence.
      const double* kept = F.values.data() + (F.seq.size() - 1) * w;
      if (r.frame == F.frame.back() && r.t == F.t.back() &&
          std::equal(kept, kept + w, pool.begin() + static_cast<std::ptrdiff_t>(r.first))) {
        ++log.duplicates;
      } else if (conflicts++ == 0) {
        conflict_seq = r.seq, conflict_frames = {F.frame.back(), r.frame};
      }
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
  if (conflicts > 0)
    add_problem(log, {0, -1,
                      std::to_string(conflicts) + " frame" + (conflicts == 1 ? "" : "s") +
                          " under a sequence number another frame of other values has (the first: seq " +
                          std::to_string(conflict_seq) + ", frame " + std::to_string(conflict_frames.first) +
                          " and frame " + std::to_string(conflict_frames.second) +
                          "): two runs in one log? Only the first of each number is kept"});
  if (!F.seq.empty() && F.seq.front() > 0) {
    log.gaps.insert(log.gaps.begin(), SeqGap{-1, F.seq.front(), -1, F.frame.front()});
    log.missing += F.seq.front();
  }
  // Frames published at the end but not in the log: the end message knows how many were offered.
  // Every kept seq is below offered, so offered - last - 1 cannot overflow.
  if (offered >= 0) {
    const std::int64_t last = F.seq.empty() ? -1 : F.seq.back();
    if (offered - 1 > last) {
      log.gaps.push_back({last, offered - last - 1, F.frame.empty() ? -1 : F.frame.back(), -1});
      log.missing += offered - last - 1;
    }
  }
  if (log.problems_unlisted > 0)
    log.problems.push_back({0, -1,
                            "and " + std::to_string(log.problems_unlisted) + " more problem" +
                                (log.problems_unlisted == 1 ? "" : "s") + " not listed (the first " +
                                std::to_string(LcmLog::kListedProblems) + " are)"});
  return log;
}

}  // namespace hybridsim
