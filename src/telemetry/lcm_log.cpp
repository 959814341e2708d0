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
                       std::size_t nf, const std::vector<double>* parts[FrameLayout::kParts]) {
    RawFrame r{seq, frame, t, tm, {ns, nc, nf}, pool.size()};
    for (int p = 0; p < FrameLayout::kParts; ++p) pool.insert(pool.end(), parts[p]->begin(), parts[p]->end());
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
      const std::vector<double>* parts[FrameLayout::kParts] = {&m.state, &m.raw, &m.adc, &m.updated, &m.function_value, &m.dac};
      add_frame(m.seq, m.frame, m.t, FrameTiming{.wall_time_ns = m.wall_time_ns, .wake_latency_us = m.wake_latency_us, .compute_us = m.compute_us, .overrun = m.overrun != 0, .computed = m.computed != 0},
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
        const std::vector<double>* parts[FrameLayout::kParts] = {&m.state[i], &m.raw[i], &m.adc[i], &m.updated[i], &m.function_value[i], &m.dac[i]};
        add_frame(m.seq[i], m.frame[i], m.t[i],
                  FrameTiming{.wall_time_ns = m.wall_time_ns[i], .wake_latency_us = m.wake_latency_us[i], .compute_us = m.compute_us[i], .overrun = m.overrun[i] != 0, .computed = m.computed[i] != 0},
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
      log.clock = parse_clock(m.clock);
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

}  // namespace hybridsim
