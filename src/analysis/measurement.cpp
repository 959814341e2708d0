#include "hybridsim/analysis/measurement.hpp"

#include <cmath>

namespace hybridsim {

ResponseRecorder::ResponseRecorder(const LoopSpec& spec) : range_(spec.adc.range) {
  y_.reserve(static_cast<std::size_t>(std::min<std::int64_t>(spec.frames(), 1 << 24)));
}

void ResponseRecorder::on_frame(const FrameRecord& r) {
  const auto& d = *r.digital;
  y_.push_back(d.raw(0));
  if (left_range_ < 0)
    for (std::size_t k = 0; k < d.channels(); ++k)
      if (!(std::abs(d.raw(k)) <= range_)) {
        left_range_ = r.frame;
        break;
      }
}

Measurement measure(const std::vector<double>& y, double T, double a, double zeta, const ModeFitOptions& opt) {
  Measurement m;
  ModeFitOptions o = opt;
  // The ideal damped frequency (from the loop description, not the theory) tells the fit
  // which of several significant pairs is the loop's own.
  if (o.omega_hint <= 0 && zeta < 1) o.omega_hint = a * std::sqrt(1 - zeta * zeta);
  const ModeFit f = fit_dominant_mode(y, T, o);
  m.ok = f.ok;
  m.divergent = f.divergent;
  m.oscillatory = f.oscillatory;
  m.diverged_frame = f.diverged_at;
  m.sigma = f.sigma;
  m.omega = f.omega;
  m.samples_used = f.samples_used;
  m.message = f.message;
  if (f.ok) {
    if (zeta < 1 && f.oscillatory) {
      m.figures = figures_of(f.sigma, f.omega, a, zeta);
      m.freq_ratio_uncertainty = f.omega_uncertainty / (a * std::sqrt(1 - zeta * zeta));
    } else {
      m.figures.zeta_hat = -f.sigma / a;
    }
    m.zeta_hat_uncertainty = f.sigma_uncertainty / a;
  }
  return m;
}

namespace {
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

/// The figures a measured and a theoretical root share, null where they mean nothing:
/// all of them without a root (`fig` false), the frequency ones for a real root.
void put_figures(nlohmann::json& j, const RootFigures& f, bool fig, bool osc) {
  j["freq_ratio"] = osc ? num(f.freq_ratio) : nlohmann::json();
  j["zeta_hat"] = fig ? num(f.zeta_hat) : nlohmann::json();
  j["a_hat_ratio"] = osc ? num(f.a_hat_ratio) : nlohmann::json();
  j["zeta_std"] = osc ? num(f.zeta_std) : nlohmann::json();
}
}  // namespace

nlohmann::json measured_json(const Measurement& m) {
  nlohmann::json j;
  j["ok"] = m.ok;
  j["divergent"] = m.divergent;
  j["oscillatory"] = m.oscillatory;
  j["diverged_frame"] = m.diverged_frame >= 0 ? nlohmann::json(m.diverged_frame) : nlohmann::json();
  const bool fig = m.ok;
  const bool osc = fig && m.oscillatory;
  j["sigma"] = fig ? num(m.sigma) : nlohmann::json();
  j["omega"] = fig ? num(m.omega) : nlohmann::json();
  put_figures(j, m.figures, fig, osc);
  j["uncertainty"] = {{"freq_ratio", osc ? num(m.freq_ratio_uncertainty) : nlohmann::json()},
                      {"zeta_hat", fig ? num(m.zeta_hat_uncertainty) : nlohmann::json()}};
  j["samples_used"] = m.samples_used;
  j["message"] = m.message;
  return j;
}

nlohmann::json theory_exact_json(const TheoryResult& t) {
  nlohmann::json j;
  const bool fig = t.principal >= 0;
  const bool osc = fig && t.oscillatory;
  put_figures(j, t.figures, fig, osc);
  j["max_abs_root"] = t.max_abs_root;
  j["stable"] = t.stable;
  j["oscillatory"] = t.oscillatory;
  j["ideal"] = {{"a", t.a}, {"zeta", t.zeta}};
  j["delay_roots"] = t.delay_roots;
  nlohmann::json roots = nlohmann::json::array();
  for (std::size_t i = 0; i < t.roots.size(); ++i) {
    const auto& r = t.roots[i];
    const bool principal = static_cast<int>(i) == t.principal ||
                           (t.principal >= 0 && std::abs(r.z - std::conj(t.roots[static_cast<std::size_t>(t.principal)].z)) <= 1e-12 * r.abs &&
                            r.z.imag() < 0);
    roots.push_back({{"re", r.z.real()}, {"im", r.z.imag()}, {"abs", r.abs}, {"sigma", r.sigma}, {"omega", r.omega},
                     {"kind", principal ? "principal" : "extraneous"}});
  }
  j["roots"] = roots;
  j["message"] = t.message.empty() ? nlohmann::json() : nlohmann::json(t.message);
  return j;
}

}  // namespace hybridsim
