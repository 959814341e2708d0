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

std::string offset_text(std::uint64_t o) { return "byte " + std::to_string(o); }

/// One decoded frame before ordering.
struct RawFrame {
  std::int64_t seq, frame;
  double t;
  FrameTiming timing;
  FrameLayout layout;
  std::size_t first;  // index into the value pool
};

}  // namespace

LcmLog read_lcm_log(const std::string& path, const std::string& prefix) {
  return parse_lcm_log(read_input_file(path, "recording", InputCaps::kRecording), path, prefix);
}

LcmLog read_run_log(const std::string& path, const std::string& prefix) {
  LcmLog log = read_lcm_log(path, prefix);
  if (log.events == 0 && log.bytes > 0)
    throw InputError(path + ": not an LCM log (no event found: " +
                     (log.problems.empty() ? "?" : log.problems.front().what) + ")");
  if (!log.last_run && log.frames.size() == 0)
    throw InputError(path + ": no hybridsim messages on " + prefix + "_* (see --lcm-channel)");
  return log;
}

LcmLog parse_lcm_log(std::string_view bytes, const std::string& path, const std::string& prefix) {
  LcmLog log;
  log.path = path;
  if (bytes.size() > InputCaps::kRecording)
    throw InputError(path + ": recording is " + std::to_string(bytes.size()) +
                     " bytes, over the cap for a recording");
  const auto* buf = reinterpret_cast<const unsigned char*>(bytes.data());
  log.bytes = bytes.size();
  if (bytes.empty()) {
    log.problems.push_back({0, -1, "the file is empty"});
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
  while (o < n) {
    // Find an event header at o; garbage is skipped up to the next sync word.
    if (n - o < 4 || be32(&buf[o]) != kSync) {
      std::size_t s = o + 1;
      while (s + 4 <= n && be32(&buf[s]) != kSync) ++s;
      if (s + 4 > n) {
        log.problems.push_back({o, -1,
                                "bytes " + std::to_string(o) + " to " + std::to_string(n) +
                                    ": not an LCM event (" + std::to_string(n - o) +
                                    " bytes of garbage or a cut-off event at the end), skipped"});
        break;
      }
      log.problems.push_back({o, -1,
                              "bytes " + std::to_string(o) + " to " + std::to_string(s) +
                                  ": not an LCM event (corrupt), skipped to the next event"});
      o = s;
    }
    if (n - o < kHeader) {
      log.problems.push_back({o, index,
                              offset_text(o) + ": event " + std::to_string(index) +
                                  " is truncated (header cut off, " + std::to_string(n - o) + " of " +
                                  std::to_string(kHeader) + " bytes)"});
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
        log.problems.push_back({o, index,
                                offset_text(o) + ": event " + std::to_string(index) +
                                    " is truncated (needs " + std::to_string(need) + " bytes, " +
                                    std::to_string(n - o) + " left)"});
        break;
      }
      log.problems.push_back({o, index,
                              offset_text(o) + ": event " + std::to_string(index) +
                                  " has a corrupt header (channel " + std::to_string(clen) + " bytes, data " +
                                  std::to_string(dlen) + " bytes), skipped to the next event"});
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
      log.problems.push_back({at, ev,
                              offset_text(at) + ": event " + std::to_string(ev) + " on " + channel +
                                  " does not decode as hybridsim." + type +
                                  " (corrupt or another type), skipped"});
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
      if (!log.first_run) log.first_run = m;
      log.clock = parse_clock(m.clock);
      log.last_run = std::move(m);
    } else {
      ++log.other_events;
    }
  }

  // Frames whose numbering cannot be right are damaged: they are reported and left out,
  // so that one corrupt sequence number cannot claim billions of missing frames.
  const std::int64_t offered = frames_offered(log.last_run);
  std::vector<std::size_t> order;
  order.reserve(raw.size());
  std::int64_t damaged = 0;
  std::size_t first_damaged = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (plausible(raw[i].seq, raw[i].frame, offered)) {
      order.push_back(i);
    } else if (damaged++ == 0) {
      first_damaged = i;
    }
  }
  if (damaged > 0)
    log.problems.push_back(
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
  for (std::size_t idx : order) {
    const RawFrame& r = raw[idx];
    if (!r.layout.same_shape(F)) {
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
  // Every kept seq is below offered, so offered - last - 1 cannot overflow.
  if (offered >= 0) {
    const std::int64_t last = F.seq.empty() ? -1 : F.seq.back();
    if (offered - 1 > last) {
      log.gaps.push_back({last, offered - last - 1, F.frame.empty() ? -1 : F.frame.back(), -1});
      log.missing += offered - last - 1;
    }
  }
  return log;
}

}  // namespace hybridsim
