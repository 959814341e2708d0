// The LCM log reader for Python (hybridsim/_log.py read_log, analyze): the library's
// read_run_log (the checks of `hybridsim analyze`), its frames as numpy arrays in the
// columns of `hybridsim analyze --csv` (frame_columns, the one definition write_frames_csv
// writes), and analyze_lcm_log's document. Built from memory: no CSV or JSON text.
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "hybridsim/emulator/clock.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"
#include "json_py.hpp"

namespace py = pybind11;

namespace hybridsim::python {

// Named, so that a unity batch with the other bindings' file-local helpers cannot clash.
namespace log_impl {
namespace {

/// Text from a log as str: a damaged message may hold any bytes, so invalid UTF-8 is
/// replaced (U+FFFD) rather than raising.
py::str text(const std::string& s) {
  PyObject* o = PyUnicode_DecodeUTF8(s.data(), static_cast<Py_ssize_t>(s.size()), "replace");
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(o);
}

/// A JSON text of a run message (config_json, summary_json) as Python objects; None when
/// empty or not JSON.
py::object parsed(const std::string& json_text) {
  if (json_text.empty()) return py::none();
  const auto j = nlohmann::json::parse(json_text, nullptr, false);
  return j.is_discarded() ? py::object(py::none()) : to_python(j);
}

/// Every field of a run_t (lcm/run_t.lcm), as the message holds it (NaN stays NaN).
py::dict run_dict(const run_t& r) {
  py::dict d;
  d["seq"] = r.seq;
  d["wall_time_ns"] = r.wall_time_ns;
  d["status"] = text(r.status);
  d["loop"] = text(r.loop);
  d["clock"] = text(r.clock);
  d["frame_s"] = r.frame_s;
  d["a"] = r.a;
  d["zeta"] = r.zeta;
  d["frames_total"] = r.frames_total;
  d["frames_done"] = r.frames_done;
  d["completed"] = py::bool_(r.completed != 0);
  d["publish_every"] = r.publish_every;
  d["batch"] = r.batch;
  d["frames_published"] = r.frames_published;
  d["frames_dropped"] = r.frames_dropped;
  d["messages"] = r.messages;
  d["publish_errors"] = r.publish_errors;
  d["measured_ok"] = py::bool_(r.measured_ok != 0);
  d["zeta_hat"] = r.zeta_hat;
  d["freq_ratio"] = r.freq_ratio;
  d["theory_zeta_hat"] = r.theory_zeta_hat;
  d["theory_freq_ratio"] = r.theory_freq_ratio;
  d["wake_latency_p50_us"] = r.wake_latency_p50_us;
  d["wake_latency_p99_us"] = r.wake_latency_p99_us;
  d["wake_latency_max_us"] = r.wake_latency_max_us;
  d["compute_p50_us"] = r.compute_p50_us;
  d["compute_p99_us"] = r.compute_p99_us;
  d["compute_max_us"] = r.compute_max_us;
  d["overruns"] = r.overruns;
  d["config_json"] = text(r.config_json);
  d["summary_json"] = text(r.summary_json);
  return d;
}

py::object run_or_none(const std::optional<run_t>& r) { return r ? py::object(run_dict(*r)) : py::none(); }

/// The log: lcm_log_json's facts (its frame count as frame_count), the channel prefix, the
/// clock, the first and last run messages, the first's config and the last's summary
/// parsed, the CSV column names in order, and frames: one numpy array per column (int64
/// for frame, seq, wall_time_ns; bool for overrun; float64 for the others), keyed by the
/// column's name (a repeated name gets .1, .2, ... as pandas reads such a CSV).
py::dict read_log(const std::string& path, const std::string& channel) {
  std::optional<LcmLog> log;
  std::vector<FrameColumn> cols;
  nlohmann::json facts;
  {
    py::gil_scoped_release nogil;
    log.emplace(read_run_log(path, channel));
    cols = frame_columns(*log);
    facts = lcm_log_json(*log);
  }
  const LoggedFrames& F = log->frames;
  const auto n = static_cast<py::ssize_t>(F.size());

  py::dict frames;
  py::list columns;
  std::set<std::string> keys;
  std::vector<std::pair<const FrameColumn*, void*>> fill;
  fill.reserve(cols.size());
  for (const auto& c : cols) {
    py::array a;
    if (c.source == FrameColumn::Overrun)
      a = py::array_t<bool>(n);
    else if (c.integral())
      a = py::array_t<std::int64_t>(n);
    else
      a = py::array_t<double>(n);
    std::string key = c.name;
    for (int k = 1; !keys.insert(key).second; ++k) key = c.name + "." + std::to_string(k);
    columns.append(text(c.name));
    frames[text(key)] = a;
    fill.emplace_back(&c, a.mutable_data());
  }
  {
    py::gil_scoped_release nogil;
    const std::size_t rows = F.size();
    for (const auto& [c, data] : fill) {
      if (c->source == FrameColumn::Overrun) {
        auto* out = static_cast<bool*>(data);
        for (std::size_t i = 0; i < rows; ++i) out[i] = c->integer(F, i) != 0;
      } else if (c->integral()) {
        auto* out = static_cast<std::int64_t*>(data);
        for (std::size_t i = 0; i < rows; ++i) out[i] = c->integer(F, i);
      } else {
        auto* out = static_cast<double*>(data);
        for (std::size_t i = 0; i < rows; ++i) out[i] = c->real(F, i);
      }
    }
  }

  auto d = to_python(facts).cast<py::dict>();
  d["frame_count"] = d.attr("pop")("frames");
  d["channel"] = text(channel);
  d["clock"] = log->clock ? py::object(py::str(clock_name(*log->clock))) : py::none();
  d["first_run"] = run_or_none(log->first_run);
  d["last_run"] = run_or_none(log->last_run);
  d["config"] = log->first_run ? parsed(log->first_run->config_json) : py::none();
  d["summary"] = log->last_run ? parsed(log->last_run->summary_json) : py::none();
  d["columns"] = columns;
  d["frames"] = frames;
  return d;
}

/// analyze_lcm_log's document: what `hybridsim analyze LOG --json` writes.
py::object analyze(const std::string& path, const std::string& channel) {
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    const LcmLog log = read_run_log(path, channel);
    j = analyze_lcm_log(log).json;
  }
  return to_python(j);
}

}  // namespace
}  // namespace log_impl

void bind_log(py::module_& m) {
  m.def("_read_log", &log_impl::read_log, py::arg("path"), py::arg("channel") = "HYBRIDSIM",
        "The frames and facts of an LCM log (use hybridsim.read_log). Raises InputError when the "
        "file cannot be read, is not an LCM log or has no hybridsim message on CHANNEL_*.");
  m.def("_analyze", &log_impl::analyze, py::arg("path"), py::arg("channel") = "HYBRIDSIM",
        "The analysis document of an LCM log, as `hybridsim analyze LOG --json` writes it "
        "(use hybridsim.analyze).");
}

}  // namespace hybridsim::python
