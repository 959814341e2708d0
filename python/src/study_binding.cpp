// hybridsim._hybridsim's studies: theory, run, require and sweep through the library's
// pipeline (study/), the engine working without the GIL. Each returns the command's --json
// document as Python objects (hybridsim/__init__.py wraps them in result types) and, for
// a run, the frames as numpy arrays straight from memory.
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <thread>
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/analysis/loop_sweep.hpp"
#include "hybridsim/analysis/sweep.hpp"
#include "hybridsim/spec/distinct_files.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "hybridsim/study/study_report.hpp"
#include "hybridsim/telemetry/csv_writer.hpp"
#include "hybridsim/telemetry/frame_table.hpp"
#include "json_py.hpp"
#include "py_loop.hpp"

namespace py = pybind11;

namespace hybridsim::python {

namespace {

/// The most memory Run.frames may take (the frames are kept whole, in memory).
constexpr double kMaxFrameBytes = 8.0 * (1ull << 30);

std::vector<std::pair<std::string, double>> named_values(const py::handle& op, const std::string& key) {
  std::vector<std::pair<std::string, double>> out;
  if (op.is_none()) return out;
  if (py::isinstance<py::str>(op)) return parse_named_values(py::str(op), key);  // "alpha=2deg,q=0"
  if (!py::isinstance<py::dict>(op))
    throw InputError(key + ": expected a dict of name: value, or \"name=value,...\"");
  for (const auto& [k, v] : op.cast<py::dict>()) {
    if (!py::isinstance<py::str>(k)) throw InputError(key + ": names must be strings");
    out.emplace_back(py::str(k), number_of(v, key + "[" + std::string(py::str(k)) + "]"));
  }
  return out;
}

py::array_t<std::complex<double>> z_roots(const TheoryResult& t) {
  py::array_t<std::complex<double>> a(static_cast<py::ssize_t>(t.roots.size()));
  auto w = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < t.roots.size(); ++i) w(static_cast<py::ssize_t>(i)) = t.roots[i].z;
  return a;
}

py::array_t<std::complex<double>> complex_array(const std::vector<std::complex<double>>& v) {
  py::array_t<std::complex<double>> a(static_cast<py::ssize_t>(v.size()));
  auto w = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) w(static_cast<py::ssize_t>(i)) = v[i];
  return a;
}

PrepareOptions prepare_options(const PyLoop& loop, const py::handle& op, const py::handle& mode,
                               const py::handle& channel) {
  PrepareOptions p;
  p.op = named_values(op, "op");
  p.op_origin = "op";
  if (!mode.is_none()) {
    if (py::isinstance<py::bool_>(mode) || !py::hasattr(mode, "__index__"))
      throw InputError("mode: expected a mode number (an integer), got " +
                       std::string(py::str(py::type::of(mode).attr("__name__"))));
    p.mode = std::string(py::str(py::reinterpret_borrow<py::object>(mode).cast<py::int_>()));
  }
  p.mode_origin = "mode";
  if (!channel.is_none()) p.channel = py::str(channel);
  p.channel_origin = "channel";
  p.loop_origin = loop.origin;
  return p;
}

py::tuple theory(const PyLoop& loop, const py::dict& settings, const py::handle& op) {
  const LoopSpec spec = spec_with(loop, settings, SettingsUse::Analyze);
  const PrepareOptions popt = prepare_options(loop, op, py::none(), py::none());
  PreparedLoop p;
  nlohmann::json doc;
  {
    py::gil_scoped_release nogil;
    p = prepare(spec, popt);
    doc = theory_document(spec, p);
  }
  py::list modes;
  for (const LoopMode& m : p.modes) {
    py::dict d;
    d["number"] = m.number;
    d["name"] = m.name();
    d["kind"] = to_string(m.kind);
    d["s"] = m.s;
    d["a"] = m.a;
    d["freq_hz"] = m.freq_hz();
    d["zeta"] = m.zeta;
    modes.append(d);
  }
  return py::make_tuple(to_python(doc), z_roots(p.full_theory), complex_array(p.full_theory.ideal_roots),
                        modes);
}

RealtimeOptions realtime_options(const py::dict& rt) {
  RealtimeOptions o;
  o.lock_memory = false;  // a Python process: mlockall would pin the interpreter's heap too
  for (const auto& [k, v] : rt) {
    if (v.is_none()) continue;
    const std::string key = py::str(k);
    if (key == "rt_priority")
      o.rt_priority = v.cast<int>();
    else if (key == "cpu")
      o.cpu = v.cast<int>();
    else if (key == "analog_cpu")
      o.analog_cpu = v.cast<int>();
    else if (key == "lock_memory")
      o.lock_memory = v.cast<bool>();
    else if (key == "startup_grace")
      o.startup_grace = v.cast<std::int64_t>();
    else if (key == "overrun") {
      const std::string s = py::str(v);
      if (s == "hold")
        o.overrun = RealtimeOptions::Overrun::Hold;
      else if (s == "stop")
        o.overrun = RealtimeOptions::Overrun::Stop;
      else
        throw InputError("overrun: '" + s + "' is not one of hold, stop");
    } else {
      throw InputError(key + ": not a real-time setting");
    }
  }
  return o;
}

py::tuple run(const PyLoop& loop, const py::dict& settings, const py::handle& op, const py::handle& mode,
              const py::handle& channel, const std::string& clock, const py::dict& rt, bool keep_frames,
              const std::string& csv_path) {
  if (clock != "virtual" && clock != "realtime")
    throw InputError("clock: '" + clock + "' is not one of virtual, realtime");
  const LoopSpec spec = spec_with(loop, settings, SettingsUse::Run);
  const PrepareOptions popt = prepare_options(loop, op, mode, channel);
  // No output over what the loop is read from (its file, the tables it names).
  check_distinct_files({{"csv", csv_path}}, loop_inputs(loop.loop_file, loop.table_file, "loop", "table"));
  const RealtimeOptions ro = realtime_options(rt);
  if (clock == "virtual" && !rt.empty())
    for (const auto& [k, v] : rt)
      if (!v.is_none()) throw InputError(std::string(py::str(k)) + ": needs clock=\"realtime\"");
  PreparedLoop p;
  {
    py::gil_scoped_release nogil;
    p = prepare(spec, popt);
  }
  LoopRun lr(p);
  const std::int64_t frames = keep_frames ? lr.emulator().spec().frames() : 0;
  if (FrameTable::bytes_for(lr.emulator(), frames) > kMaxFrameBytes)
    throw InputError(
        "duration: " + std::to_string(frames) + " frames would take " +
        std::to_string(static_cast<long long>(FrameTable::bytes_for(lr.emulator(), frames) / 1e9)) +
        " GB in memory (at most 8 GiB): pass frames=False, or a shorter duration");
  FrameTable table(lr.emulator(), frames);
  TeeSink sinks;
  if (keep_frames) sinks.add(&table);
  std::unique_ptr<CsvFrameWriter> csv;
  if (!csv_path.empty()) sinks.add((csv = std::make_unique<CsvFrameWriter>(csv_path, lr.emulator())).get());
  RunStats r;
  RunVerdict v;
  nlohmann::json doc;
  // The run works in a thread of its own, without the GIL, while this one checks every 50 ms
  // for a signal Python has caught (Ctrl-C): the run then stops at a frame boundary, its
  // outputs are closed, and the KeyboardInterrupt is raised here, as for any Python code.
  std::atomic<bool> stop{false};
  bool interrupted = false;
  {
    std::exception_ptr failure;
    std::promise<void> finished;
    std::future<void> done = finished.get_future();
    std::thread worker([&] {
      try {
        r = lr.run(&sinks, RunClock{clock == "realtime" ? &ro : nullptr, &stop});
        v = lr.judge(r);
        doc = run_document(lr, r, v);
      } catch (...) {
        failure = std::current_exception();
      }
      finished.set_value();
    });
    {
      py::gil_scoped_release nogil;
      while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          PyErr_Clear();  // raised again below, once the run has stopped
          interrupted = true;
          stop.store(true);
        }
      }
    }
    worker.join();
    if (failure) std::rethrow_exception(failure);
  }
  if (interrupted) {
    if (csv) csv->close();
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  std::string lost;
  if (csv) {
    const CsvOutcome c = csv->close();
    doc["outputs"]["csv"] = {{"path", c.path},
                             {"rows", c.rows},
                             {"rows_lost", c.rows_lost},
                             {"complete", c.ok()},
                             {"error", c.ok() ? nlohmann::json() : nlohmann::json(c.error)}};
    if (!c.ok()) lost = c.error;
  } else {
    doc["outputs"]["csv"] = nullptr;
  }
  doc["lcm"] = {{"enabled", false}};
  py::dict cols;
  if (keep_frames) {
    const auto n = static_cast<py::ssize_t>(table.rows());
    const auto& names = table.columns();
    py::array_t<std::int64_t> frame(n);
    std::copy(table.frame().begin(), table.frame().end(), frame.mutable_data());
    cols[py::str(names[0])] = frame;
    py::array_t<double> t(n);
    std::copy(table.t().begin(), table.t().end(), t.mutable_data());
    cols[py::str(names[1])] = t;
    for (std::size_t c = 2; c < names.size(); ++c) {
      py::array_t<double> col(n);
      table.copy_column(c, col.mutable_data());
      cols[py::str(names[c])] = col;
    }
  }
  std::string error = lost;
  if (!r.completed && !r.stopped_by_signal)
    error = r.error;
  else if (!v.diverged.empty())
    error = v.diverged;
  return py::make_tuple(to_python(doc), cols, error);
}

std::vector<Mechanism> mechanisms_of(const py::handle& m) {
  if (m.is_none()) return all_mechanisms();
  if (py::isinstance<py::str>(m)) return parse_mechanisms(py::str(m), "mechanisms");
  std::vector<Mechanism> out;
  for (const auto& e : m) {
    if (!py::isinstance<py::str>(e))
      throw InputError("mechanisms: expected names (none, analog, filtered, digital)");
    out.push_back(parse_mechanism(py::str(e), "mechanisms"));
  }
  if (out.empty()) throw InputError("mechanisms: no mechanism");
  return out;
}

DampingErrorKind damping_of(const std::string& s) {
  if (s == "relative") return DampingErrorKind::Relative;
  if (s == "absolute") return DampingErrorKind::Absolute;
  throw InputError("damping_error: '" + s + "' is not one of relative, absolute");
}

std::vector<int> modes_of(const py::handle& mode, std::size_t n) {
  if (mode.is_none()) return {};
  if (py::isinstance<py::str>(mode)) return parse_mode_choice(py::str(mode), n, "mode");
  std::string text;
  if (py::hasattr(mode, "__index__") && !py::isinstance<py::bool_>(mode)) {
    text = py::str(py::reinterpret_borrow<py::object>(mode).cast<py::int_>());
  } else {
    for (const auto& e : mode)
      text += (text.empty() ? "" : ",") +
              std::string(py::str(py::reinterpret_borrow<py::object>(e).cast<py::int_>()));
  }
  return parse_mode_choice(text, n, "mode");
}

double fraction_of(const py::handle& v) {
  // A string as the CLI reads it ("1%"), a number as the fraction it is.
  if (py::isinstance<py::str>(v)) return parse_fraction(py::str(v), "max_error");
  const double f = number_of(v, "max_error");
  if (!(f > 0) || !(f < 1))
    throw InputError("max_error: must be between 0 and 100% (e.g. 1% or 0.01), got '" +
                     std::string(py::str(v)) + "'");
  return f;
}

py::object require(const py::handle& loop, const py::handle& max_error, const std::string& damping,
                   const py::handle& mechanisms, double tf_ratio, const py::handle& op,
                   const py::handle& mode) {
  const PyLoop& l = loop.cast<const PyLoop&>();
  nlohmann::json doc;
  if (l.builtin) {
    if (!op.is_none()) throw InputError("op: the built-in loop is linear (it has no operating point)");
    if (!mode.is_none()) throw InputError("mode: the built-in loop has one mode");
    FrameRateQuery q;
    q.a = l.spec.a;
    q.zeta = l.spec.zeta;
    q.max_error = fraction_of(max_error);
    q.damping = damping_of(damping);
    q.mechanisms = mechanisms_of(mechanisms);
    q.tf_ratio = tf_ratio;
    py::gil_scoped_release nogil;
    doc = frame_rate_json(q, required_frame_rate(q));
  } else {
    LoopSpec spec = l.spec;
    apply_settings(spec, l.settings, SettingsUse::Analyze);
    const LoopSpec lin = linear_loop(spec, named_values(op, "op"), "op");
    LoopFrameRateQuery q;
    q.max_error = fraction_of(max_error);
    q.damping = damping_of(damping);
    q.mechanisms = mechanisms_of(mechanisms);
    q.tf_ratio = tf_ratio;
    q.modes = modes_of(mode, continuous_modes_of(lin, q.tf_ratio, q.theory).size());
    py::gil_scoped_release nogil;
    doc = loop_frame_rate_json(q, required_frame_rate(lin, q));
  }
  return to_python(doc);
}

std::vector<double> values_of(const py::handle& v, const std::string& key, bool duration) {
  if (py::isinstance<py::str>(v)) {
    const std::string s = py::str(v);
    return duration ? parse_duration_values(s, key) : parse_sweep_values(s, key);
  }
  std::vector<double> out;
  if (py::hasattr(v, "__float__") && !(py::hasattr(v, "ndim") && v.attr("ndim").cast<int>() != 0))
    return {duration ? duration_of(v, key) : number_of(v, key)};
  for (const auto& e : v) out.push_back(duration ? duration_of(e, key) : number_of(e, key));
  if (out.empty()) throw InputError(key + ": no values");
  if (out.size() > 100000) throw InputError(key + ": more than 100000 values");
  return out;
}

py::object sweep(const py::handle& loop, const py::handle& zeta, const py::handle& aT,
                 const py::handle& frame, const py::handle& mechanisms, double tf_ratio, const py::handle& op,
                 const py::handle& mode, bool measure, const std::string& integrator, unsigned threads) {
  const PyLoop& l = loop.cast<const PyLoop&>();
  nlohmann::json doc;
  if (l.builtin) {
    if (!frame.is_none()) throw InputError("frame: the built-in loop sweeps aT (frame needs a loop file)");
    if (!op.is_none()) throw InputError("op: the built-in loop is linear (it has no operating point)");
    if (!mode.is_none()) throw InputError("mode: the built-in loop has one mode");
    SweepOptions so;
    so.zetas = zeta.is_none() ? std::vector<double>{l.spec.zeta} : values_of(zeta, "zeta", false);
    so.aTs = aT.is_none() ? std::vector<double>{0.1} : values_of(aT, "aT", false);
    so.mechanisms = mechanisms_of(mechanisms);
    so.tf_ratio = tf_ratio;
    so.a = l.spec.a;
    so.measure = measure;
    if (integrator == "exact")
      so.integrator = SolverSpec::Integrator::Exact;
    else if (integrator == "cvode")
      so.integrator = SolverSpec::Integrator::Cvode;
    else
      throw InputError("integrator: '" + integrator + "' is not one of exact, cvode");
    so.threads = threads;
    validate(so);
    py::gil_scoped_release nogil;
    const auto pts = run_sweep(so);
    doc = sweep_json(so, pts);
  } else {
    if (!zeta.is_none()) throw InputError("zeta: a loop file has no single zeta (it sweeps its modes)");
    if (!aT.is_none()) throw InputError("aT: a loop file has no single a: give frame=[...]");
    if (frame.is_none())
      throw InputError("frame: sweeping a loop file needs the frame times, e.g. frame=[1e-3, 2e-3]");
    LoopSpec spec = l.spec;
    apply_settings(spec, l.settings, SettingsUse::Analyze);
    const LoopSpec lin = linear_loop(spec, named_values(op, "op"), "op");
    LoopSweepOptions lo;
    lo.frames_s = values_of(frame, "frame", true);
    lo.mechanisms = mechanisms_of(mechanisms);
    lo.tf_ratio = tf_ratio;
    const std::vector<LoopMode> modes = continuous_modes_of(lin, lo.tf_ratio, lo.theory);
    lo.modes = modes_of(mode, modes.size());
    py::gil_scoped_release nogil;
    const auto pts = run_loop_sweep(lin, modes, lo);
    doc = loop_sweep_json(lin.name, modes, lo, pts);
  }
  return to_python(doc);
}

}  // namespace

void bind_study(py::module_& m) {
  m.def("_theory", &theory, py::arg("loop"), py::arg("settings"), py::arg("op") = py::none());
  m.def("_run", &run, py::arg("loop"), py::arg("settings"), py::arg("op"), py::arg("mode"),
        py::arg("channel"), py::arg("clock"), py::arg("realtime"), py::arg("keep_frames"), py::arg("csv"));
  m.def("_require", &require, py::arg("loop"), py::arg("max_error"), py::arg("damping_error"),
        py::arg("mechanisms"), py::arg("tf_ratio"), py::arg("op"), py::arg("mode"));
  m.def("_sweep", &sweep, py::arg("loop"), py::arg("zeta"), py::arg("aT"), py::arg("frame"),
        py::arg("mechanisms"), py::arg("tf_ratio"), py::arg("op"), py::arg("mode"), py::arg("measure"),
        py::arg("integrator"), py::arg("threads"));
}

}  // namespace hybridsim::python
