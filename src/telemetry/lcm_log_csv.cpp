// A log's frames as columns (lcm_log.hpp frame_columns) and as CSV (write_frames_csv): the
// columns of `hybridsim run --csv`, then seq and the timing.
#include "hybridsim/telemetry/lcm_log.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"

namespace hybridsim {

std::vector<FrameColumn> frame_columns(const LcmLog& log) {
  const auto& F = log.frames;
  nlohmann::json config;
  if (log.last_run) config = nlohmann::json::parse(log.last_run->config_json, nullptr, false);
  if (!config.is_object()) config = nlohmann::json::object();
  FrameNames names;
  if (config.contains("states"))
    for (const auto& s : config["states"]) names.states.push_back(s.value("name", ""));
  if (config.contains("channels"))
    for (const auto& c : config["channels"])
      names.channels.push_back(c.is_string() ? c.get<std::string>() : "");
  if (config.contains("functions"))
    for (const auto& fn : config["functions"]) names.functions.push_back(fn.value("name", ""));
  // The filtered differentiators' states follow the patch's, one per channel.
  for (std::size_t i = names.states.size(), k = 0; i < F.nstates && k < names.channels.size(); ++i, ++k)
    names.states.push_back("w_" + names.channels[k]);
  const std::vector<std::string> csv = csv_columns(F, names);  // frame, t, then the row's fields
  std::vector<FrameColumn> cols;
  cols.reserve(csv.size() + 5);
  cols.push_back({csv[0], FrameColumn::Frame});
  cols.push_back({csv[1], FrameColumn::Time});
  for (std::size_t f = 0; f < F.width(); ++f)
    cols.push_back({csv[2 + f], FrameColumn::Field, F.index(F.csv_field(f))});
  cols.push_back({"seq", FrameColumn::Seq});
  cols.push_back({"wall_time_ns", FrameColumn::WallTimeNs});
  cols.push_back({"wake_latency_us", FrameColumn::WakeLatencyUs});
  cols.push_back({"compute_us", FrameColumn::ComputeUs});
  cols.push_back({"overrun", FrameColumn::Overrun});
  return cols;
}

void write_frames_csv(const LcmLog& log, const std::string& path) {
  PendingFile out(path, "--csv");
  write_frames_csv(log, out);
}

void write_frames_csv(const LcmLog& log, PendingFile& out) {
  const auto& F = log.frames;
  const std::vector<FrameColumn> cols = frame_columns(log);
  std::string text;
  for (const auto& c : cols) text += (text.empty() ? "" : ",") + c.name;
  text += '\n';
  std::vector<char> line(64 * cols.size());
  for (std::size_t i = 0; i < F.size(); ++i) {
    char* p = line.data();
    char* end = p + line.size();
    for (std::size_t k = 0; k < cols.size(); ++k) {
      const FrameColumn& c = cols[k];
      if (k > 0) *p++ = ',';
      p = c.integral() ? std::to_chars(p, end, c.integer(F, i)).ptr : std::to_chars(p, end, c.real(F, i)).ptr;
    }
    *p++ = '\n';
    text.append(line.data(), static_cast<std::size_t>(p - line.data()));
    if (text.size() >= (1u << 16)) {
      if (!out.write(text.data(), text.size())) break;
      text.clear();
    }
  }
  if (!out.write(text.data(), text.size()) || !out.commit())
    throw RunError(out.flag() + ": " + out.path() + ": write failed (" + out.error() + ")");
}

}  // namespace hybridsim
