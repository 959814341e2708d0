#include "run_outcome.hpp"

#include <cstdio>

#include "realtime_options.hpp"

namespace hybridsim::cli {

nlohmann::json outputs_json(const CsvOutcome* csv, RunLosses& losses) {
  nlohmann::json o = nlohmann::json::object();
  if (!csv) {
    o["csv"] = nullptr;
    return o;
  }
  o["csv"] = {{"path", csv->path},
              {"rows", csv->rows},
              {"rows_lost", csv->rows_lost},
              {"complete", csv->ok()},
              {"error", csv->ok() ? nlohmann::json() : nlohmann::json(csv->error)}};
  if (!csv->ok()) losses.lines.push_back(csv->error);
  return o;
}

void mark_stop(nlohmann::json& summary, const RunStats& r, int signal, bool forever) {
  summary["run"]["stopped_by_signal"] = r.stopped_by_signal;
  summary["run"]["signal"] =
      r.stopped_by_signal && signal ? nlohmann::json(signal_name(signal)) : nlohmann::json();
  if (r.stopped_by_signal && signal)
    summary["run"]["error"] = "stopped by " + signal_name(signal) + " at frame " + std::to_string(r.frames);
  if (forever) summary["config"]["frames"] = nullptr;
}

int run_exit_code(const RunLosses& losses, const RunStats& r, int signal, bool forever, int code) {
  for (const auto& l : losses.lines) std::fprintf(stderr, "hybridsim: error: %s\n", l.c_str());
  if (losses.any()) return 1;
  if (r.stopped_by_signal) {
    std::fprintf(stderr, "hybridsim: stopped by %s at frame %lld; every output flushed\n",
                 signal ? signal_name(signal).c_str() : "a signal", static_cast<long long>(r.frames));
    return forever ? 0 : 128 + (signal ? signal : 2);
  }
  return code;
}

}  // namespace hybridsim::cli
