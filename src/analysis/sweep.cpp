#include "hybridsim/analysis/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <exception>
#include <mutex>
#include <optional>
#include <set>
#include <ostream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/theory/paper_reference.hpp"
#include "hybridsim/theory/theory.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream ss(s);
  while (std::getline(ss, item, sep)) out.push_back(item);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

// Long enough for a clean fit: a few periods of the ideal loop, stopping before the
// response sinks to the table's round-off floor, and at least 400 frames (as the
// measured-vs-theory test does).
void size_run(LoopSpec& s) {
  const double decay = std::max(s.zeta * s.a, 1e-3);
  const double t_floor = std::log(1e8) / decay;
  const double period = 2 * M_PI / (s.a * std::sqrt(1 - s.zeta * s.zeta));
  s.timing.duration_s = std::max(std::min(6 * period, t_floor), 400 * s.timing.frame_s);
}

}  // namespace

std::vector<double> parse_sweep_values(const std::string& text, const std::string& flag,
                                       std::size_t max_points) {
  const std::string t = trim_blanks(text);
  if (t.empty()) throw InputError(flag + ": empty value");
  std::vector<double> out;
  if (t.find(':') != std::string::npos) {
    const auto parts = split(t, ':');
    if (parts.size() != 3)
      throw InputError(flag + ": bad range '" + text +
                       "' (use lo:hi:step, lo:hi:xFACTOR, a value or a comma list)");
    const double lo = parse_number(parts[0], flag + " (range start)");
    const double hi = parse_number(parts[1], flag + " (range end)");
    if (lo > hi) throw InputError(flag + ": bad range '" + text + "': start > end");
    std::string step_text = trim_blanks(parts[2]);
    const bool geometric = !step_text.empty() && (step_text[0] == 'x' || step_text[0] == '*');
    if (geometric) step_text = step_text.substr(1);
    const double step = parse_number(step_text, flag + " (range step)");
    if (geometric) {
      if (!(step > 1)) throw InputError(flag + ": range factor must be > 1, got '" + parts[2] + "'");
      if (!(lo > 0)) throw InputError(flag + ": a geometric range needs a start > 0");
      const double n = std::floor(std::log(hi / lo) / std::log(step) + 1e-9);
      if (n + 1 > static_cast<double>(max_points))
        throw InputError(flag + ": range '" + text + "' has more than " + std::to_string(max_points) +
                         " values");
      for (long i = 0; i <= static_cast<long>(n); ++i)
        out.push_back(lo * std::pow(step, static_cast<double>(i)));
    } else {
      if (!(step > 0)) throw InputError(flag + ": range step must be > 0, got '" + parts[2] + "'");
      const double n = std::floor((hi - lo) / step + 1e-9);
      if (n + 1 > static_cast<double>(max_points))
        throw InputError(flag + ": range '" + text + "' has more than " + std::to_string(max_points) +
                         " values");
      for (long i = 0; i <= static_cast<long>(n); ++i) {
        // lo + i step to 12 significant digits, so 0.05:0.95:0.05 gives 0.15, not 0.15000000000000002.
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.12g", lo + static_cast<double>(i) * step);
        const double v = std::strtod(buf, nullptr);
        out.push_back(v);
      }
    }
  } else {
    for (const auto& item : split(t, ',')) {
      if (trim_blanks(item).empty()) throw InputError(flag + ": empty item in list '" + text + "'");
      out.push_back(parse_number(item, flag));
    }
    if (out.size() > max_points)
      throw InputError(flag + ": more than " + std::to_string(max_points) + " values");
  }
  return out;
}

std::vector<double> parse_duration_values(const std::string& text, const std::string& flag,
                                          std::size_t max_points) {
  // Each item turned into seconds for parse_sweep_values (which names the flag in its errors).
  const char sep = text.find(':') != std::string::npos ? ':' : ',';
  std::stringstream in(text);
  std::string item, rebuilt;
  int i = 0;
  while (std::getline(in, item, sep)) {
    if (i++) rebuilt += sep;
    if (sep == ':' && i == 3 && !item.empty() && item[0] == 'x') {
      rebuilt += item;  // a geometric factor has no unit
      continue;
    }
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", parse_duration(item, flag));
    rebuilt += b;
  }
  return parse_sweep_values(rebuilt, flag, max_points);
}

void validate(const SweepOptions& o) {
  if (o.zetas.empty()) throw InputError("--zeta: no values");
  if (o.aTs.empty()) throw InputError("--aT: no values");
  for (double z : o.zetas)
    if (!(z >= 0) || !std::isfinite(z)) throw InputError("--zeta: must be >= 0, got " + format_double(z));
  for (double v : o.aTs) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError("--aT: must be > 0, got " + format_double(v));
    if (v > kMaxAT)
      throw InputError("--aT: " + format_short(v) + " is beyond " + format_short(kMaxAT) +
                       " (a frame of more than 1600 cycles of the loop)");
    if (v < kMinAT)
      throw InputError("--aT: " + format_short(v) + " is below " + format_short(kMinAT) + " (" + kMinATWhy +
                       ")");
  }
  {
    const std::set<double> z(o.zetas.begin(), o.zetas.end()), t(o.aTs.begin(), o.aTs.end());
    if (z.size() != o.zetas.size()) throw InputError("--zeta: repeated value");
    if (t.size() != o.aTs.size()) throw InputError("--aT: repeated value");
  }
  if (o.mechanisms.empty()) throw InputError("--mechanisms: no mechanism");
  if (!(o.tf_ratio > 0) || !std::isfinite(o.tf_ratio)) throw InputError("--tf-ratio: must be > 0");
  if (!(o.a > 0) || !std::isfinite(o.a)) throw InputError("--freq: must be positive");
}

SweepPoint sweep_point(double zeta, double aT, Mechanism m, const SweepOptions& o) {
  SweepPoint p;
  p.zeta = zeta;
  p.aT = aT;
  p.mechanism = m;
  LoopSpec spec = make_mechanism_loop(o.a, zeta, aT, m, o.tf_ratio);
  spec.solver.integrator = o.integrator;
  const bool oscillatory = zeta < 1;
  if (oscillatory) size_run(spec);

  const TheoryResult t = analyze(spec);
  p.stable = t.stable;
  p.max_abs_root = t.max_abs_root;
  p.marginal = t.marginal;
  p.exact_oscillatory = t.oscillatory;
  p.exact_split = t.split;
  if (t.oscillatory || t.split) {
    // A pair split into real roots (zeta near 1 without updating) has no damped
    // frequency; its damping figure is the slower real root's.
    p.exact_zeta_hat = t.figures.zeta_hat;
    p.exact_zeta_err = p.exact_zeta_hat - zeta;
    if (t.oscillatory) {
      p.exact_freq_ratio = t.figures.freq_ratio;
      p.exact_freq_err_pct = 100 * (p.exact_freq_ratio - 1);
    }
    for (int i : t.real_roots) {
      const auto& r = t.roots[static_cast<std::size_t>(i)];
      p.exact_real_roots.push_back({r.z.real(), r.sigma});
    }
  }
  if (const auto s = paper_series(spec)) {
    p.series_source = s->source;
    p.series_freq_err_pct = 100 * (s->freq_ratio - 1);
    p.series_zeta_err = s->zeta_hat - zeta;
  }

  if (!o.measure) return p;
  if (!oscillatory) {
    p.measured_status = "skipped";
    p.measured_message = "zeta >= 1: no oscillatory pair to measure";
    return p;
  }
  // The measurement sees only the emulator's output and the loop's ideal a and zeta.
  try {
    Emulator em(spec);
    ResponseRecorder rec(em.spec());
    const RunStats run = em.run(&rec);
    const Measurement meas = measure(rec, spec.frame(), spec.a, spec.zeta);
    if (meas.divergent) {
      p.measured_status = "unstable";
      p.measured_message = "the response diverged";
      if (rec.left_adc_range_at() >= 0)
        p.measured_message +=
            " (left the ADC range at frame " + std::to_string(rec.left_adc_range_at()) + ")";
    } else if (!run.completed) {
      p.measured_status = "failed";
      p.measured_message = run.error;
    } else if (!meas.ok) {
      p.measured_status = "failed";
      p.measured_message = meas.message;
    } else if (!meas.oscillatory) {
      p.measured_status = "real-mode";
      p.measured_message = "the measured dominant mode is real (no damped frequency)";
    } else {
      p.measured_status = "ok";
      p.measured_zeta_err = meas.figures.zeta_hat - zeta;
      p.measured_zeta_err_unc = meas.zeta_hat_uncertainty;
      p.measured_freq_err_pct = 100 * (meas.figures.freq_ratio - 1);
      p.measured_freq_err_pct_unc = 100 * meas.freq_ratio_uncertainty;
    }
  } catch (const std::exception& e) {
    p.measured_status = "failed";
    p.measured_message = e.what();
  }
  return p;
}

std::vector<SweepPoint> run_sweep(const SweepOptions& o) { return run_sweep_until(o, nullptr).points; }

PartialSweep run_sweep_until(const SweepOptions& o, const std::atomic<bool>* stop) {
  validate(o);
  struct Task {
    double zeta, aT;
    Mechanism m;
  };
  std::vector<Task> tasks;
  for (double z : o.zetas)
    for (double aT : o.aTs)
      for (Mechanism m : o.mechanisms) tasks.push_back({z, aT, m});
  std::vector<std::optional<SweepPoint>> out(tasks.size());

  unsigned n = o.threads ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  n = static_cast<unsigned>(std::min<std::size_t>(n, tasks.size()));
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex mu;
  std::exception_ptr error;
  auto stopped = [stop] { return stop && stop->load(std::memory_order_relaxed); };
  auto worker = [&] {
    for (;;) {
      if (stopped()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= tasks.size()) return;
      try {
        out[i] = sweep_point(tasks[i].zeta, tasks[i].aT, tasks[i].m, o);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        next = tasks.size();  // stop handing out work
        return;
      }
      std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (o.progress) o.progress(done, tasks.size());
    }
  };
  if (n <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < n; ++k) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);
  PartialSweep r;
  r.total = tasks.size();
  for (auto& p : out)
    if (p) r.points.push_back(std::move(*p));
  r.stopped = r.points.size() < r.total;
  return r;
}

const std::vector<std::string>& sweep_csv_columns() {
  static const std::vector<std::string> cols = {"zeta",
                                                "aT",
                                                "frames_per_radian",
                                                "mechanism",
                                                "stable",
                                                "max_abs_root",
                                                "exact_freq_err_pct",
                                                "exact_zeta_err",
                                                "series_freq_err_pct",
                                                "series_zeta_err",
                                                "measured_freq_err_pct",
                                                "measured_zeta_err",
                                                "measured_freq_err_pct_unc",
                                                "measured_zeta_err_unc",
                                                "measured_status"};
  return cols;
}

void write_sweep_csv(std::ostream& os, const std::vector<SweepPoint>& points) {
  const auto& cols = sweep_csv_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) os << (i ? "," : "") << cols[i];
  os << '\n';
  auto num = [](double v) { return std::isfinite(v) ? format_double(v) : std::string(); };
  for (const auto& p : points) {
    os << num(p.zeta) << ',' << num(p.aT) << ',' << num(p.frames_per_radian()) << ','
       << to_string(p.mechanism) << ',' << (p.stable ? "true" : "false") << ',' << num(p.max_abs_root) << ','
       << num(p.exact_freq_err_pct) << ',' << num(p.exact_zeta_err) << ',' << num(p.series_freq_err_pct)
       << ',' << num(p.series_zeta_err) << ',' << num(p.measured_freq_err_pct) << ','
       << num(p.measured_zeta_err) << ',' << num(p.measured_freq_err_pct_unc) << ','
       << num(p.measured_zeta_err_unc) << ',' << p.measured_status << '\n';
  }
}

nlohmann::json sweep_json(const SweepOptions& o, const std::vector<SweepPoint>& points) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json mechs = nlohmann::json::array();
  for (Mechanism m : o.mechanisms) mechs.push_back(to_string(m));
  nlohmann::json j;
  j["sweep"] = {{"zeta", o.zetas},
                {"aT", o.aTs},
                {"mechanisms", mechs},
                {"a_rad_s", o.a},
                {"tf_ratio", o.tf_ratio},
                {"measured", o.measure},
                {"integrator", to_string(o.integrator)}};
  j["conventions"] = {
      {"freq_err_pct",
       "100 (freq_ratio - 1), freq_ratio = omega_hat / (a sqrt(1 - zeta^2)) (damped frequency)"},
      {"zeta_err", "zeta_hat - zeta, zeta_hat = -sigma_hat / a (paper's convention)"},
      {"fit_resolution",
       "the mode fit's resolution on this one record (from its residual); not a calibrated 1-sigma over "
       "noise seeds"}};
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : points) {
    nlohmann::json e = {{"zeta", p.zeta},
                        {"aT", p.aT},
                        {"frames_per_radian", p.frames_per_radian()},
                        {"mechanism", to_string(p.mechanism)},
                        {"stable", p.stable},
                        {"stability", p.marginal ? "marginal"
                                      : p.stable ? "stable"
                                                 : "unstable"},
                        {"max_abs_root", num(p.max_abs_root)},
                        {"exact",
                         {{"oscillatory", p.exact_oscillatory},
                          {"freq_ratio", num(p.exact_freq_ratio)},
                          {"zeta_hat", num(p.exact_zeta_hat)},
                          {"freq_err_pct", num(p.exact_freq_err_pct)},
                          {"zeta_err", num(p.exact_zeta_err)}}}};
    if (p.exact_split) {
      nlohmann::json rr = nlohmann::json::array();
      for (const auto& r : p.exact_real_roots) rr.push_back({{"z", r.z}, {"sigma", r.sigma}});
      e["exact"]["real_roots"] = std::move(rr);
    }
    e["series"] = p.series_source.empty() ? nlohmann::json()
                                          : nlohmann::json{{"source", p.series_source},
                                                           {"freq_err_pct", num(p.series_freq_err_pct)},
                                                           {"zeta_err", num(p.series_zeta_err)}};
    if (p.measured_status == "skipped" && p.measured_message.empty()) {
      e["measured"] = nullptr;
    } else {
      e["measured"] = {
          {"status", p.measured_status},
          {"freq_err_pct", num(p.measured_freq_err_pct)},
          {"zeta_err", num(p.measured_zeta_err)},
          {"fit_resolution",
           {{"freq_err_pct", num(p.measured_freq_err_pct_unc)}, {"zeta_err", num(p.measured_zeta_err_unc)}}},
          {"message", p.measured_message}};
    }
    pts.push_back(std::move(e));
  }
  j["points"] = std::move(pts);
  return j;
}

}  // namespace hybridsim
