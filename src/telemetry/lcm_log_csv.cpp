// write_frames_csv (lcm_log.hpp): a log's frames in the columns of `hybridsim run --csv`.
#include "hybridsim/telemetry/lcm_log.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"

namespace hybridsim {

void write_frames_csv(const LcmLog& log, const std::string& path) {
  PendingFile out(path, "--csv");
  write_frames_csv(log, out);
}

void write_frames_csv(const LcmLog& log, PendingFile& out) {
  std::string text;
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
  std::string header;
  for (const auto& c : csv_columns(F, names)) header += (header.empty() ? "" : ",") + c;
  header += ",seq,wall_time_ns,wake_latency_us,compute_us,overrun\n";
  text = header;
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
    puti(F.frame[i]);
    put(F.t[i]);
    p = put_csv_fields(F, F.row(i), p, end);
    puti(F.seq[i]);
    puti(F.timing[i].wall_time_ns);
    put(F.timing[i].wake_latency_us);
    put(F.timing[i].compute_us);
    puti(F.timing[i].overrun ? 1 : 0);
    p[-1] = '\n';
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
