#include "analysis_report.hpp"

#include <cmath>
#include <string>

#include "hybridsim/theory/paper_reference.hpp"

namespace hybridsim::cli {

namespace {

void row(std::FILE* out, const char* name, double fr, double zh, double ar, double zs, const char* note = "",
         const char* format = " %14.10f") {
  auto cell = [&](double v) {
    if (std::isfinite(v))
      std::fprintf(out, format, v);
    else
      std::fprintf(out, " %14s", "-");
  };
  std::fprintf(out, "  %-16s", name);
  cell(fr);
  cell(zh);
  cell(ar);
  cell(zs);
  std::fprintf(out, "%s%s\n", *note ? "  " : "", note);
}

}  // namespace

namespace {
// A root whose condition number exceeds this has lost more than half its digits' worth
// of headroom: say so next to it.
constexpr double kIllConditioned = 1e6;
}  // namespace

void print_analysis(std::FILE* out, const LoopSpec& spec, const TheoryResult& t, const Measurement* m) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::fprintf(out, "  loop dynamics against the ideal a = %.6g rad/s, zeta = %.6g\n", t.a, t.zeta);
  std::fprintf(out, "  paper's convention: freq_ratio = omega^/(a sqrt(1-zeta^2)), zeta_hat = -sigma^/a;\n");
  std::fprintf(out, "  standard:           a_hat_ratio = |s^|/a, zeta_std = -sigma^/|s^|\n");
  std::fprintf(out, "  %-16s %14s %14s %14s %14s\n", "", "freq_ratio", "zeta_hat", "a_hat_ratio", "zeta_std");
  if (m) {
    if (m->ok && m->oscillatory) {
      row(out, "measured", m->figures.freq_ratio, m->figures.zeta_hat, m->figures.a_hat_ratio,
          m->figures.zeta_std);
      row(out, "  +/- (fit)", m->freq_ratio_uncertainty, m->zeta_hat_uncertainty, nan, nan, "", " %14.2e");
    } else if (m->ok) {
      // The fit may see only the slower root of a split pair (the faster one decays
      // quickly, and may sit next to the filter pole): say so rather than list one.
      const bool unresolved = m->real_roots.size() == 1 && t.split && t.real_roots.size() == 2;
      row(out, "measured", nan, m->figures.zeta_hat, nan, nan,
          m->real_roots.size() > 1 ? "(real dominant mode: split pair, slower root)"
          : unresolved             ? "(real dominant mode; second real root not resolved by the fit)"
                                   : "(real dominant mode)");
    } else {
      std::fprintf(out, "  %-16s %s\n", "measured",
                   m->divergent ? "unstable: the response diverged" : m->message.c_str());
      if (m->divergent && m->diverged_frame >= 0)
        std::fprintf(out, "  %-16s it left the ADC range (+/-%g) at frame %lld\n", "", spec.adc.range,
                     static_cast<long long>(m->diverged_frame));
    }
  }
  if (m && m->ok && m->ambiguous) std::fprintf(out, "  %-16s note: %s\n", "", m->message.c_str());
  if (m && !m->nonlinear_note.empty()) std::fprintf(out, "  %-16s note: %s\n", "", m->nonlinear_note.c_str());
  if (t.principal >= 0 && t.oscillatory)
    row(out, "theory (exact)", t.figures.freq_ratio, t.figures.zeta_hat, t.figures.a_hat_ratio,
        t.figures.zeta_std);
  else if (t.principal >= 0)
    row(out, "theory (exact)", nan, t.figures.zeta_hat, nan, nan);
  if (t.split) {
    std::string zs;
    char b[40];
    for (int i : t.real_roots) {
      std::snprintf(b, sizeof b, "%s%.9g", zs.empty() ? "" : ", ",
                    t.roots[static_cast<std::size_t>(i)].z.real());
      zs += b;
    }
    std::fprintf(out, "  freq ratio: - (split into real roots z = %s; zeta_hat is the slower one's)\n",
                 zs.c_str());
  }
  if (const auto s = paper_series(spec)) row(out, s->source.c_str(), s->freq_ratio, s->zeta_hat, nan, nan);
  if (const auto q = paper_quote(spec)) row(out, q->source.c_str(), q->freq_ratio, q->zeta_hat, nan, nan);
  if (const auto q = paper_quote(spec)) std::fprintf(out, "  (%s)\n", q->note.c_str());
  if (!t.message.empty()) std::fprintf(out, "  theory: %s\n", t.message.c_str());
  std::fprintf(out, "  stability margin: max|z| = %.9f (%s)\n", t.max_abs_root,
               t.marginal ? "marginal"
               : t.stable ? "stable"
                          : "UNSTABLE");
  const std::vector<double> cond = root_conditions(t);
  if (t.principal >= 0 && cond[static_cast<std::size_t>(t.principal)] > kIllConditioned) {
    const double k = cond[static_cast<std::size_t>(t.principal)];
    std::fprintf(out, "  principal root ill-conditioned: condition number %.3g, z good to about %.1e\n", k,
                 k * std::numeric_limits<double>::epsilon() * t.balanced_transition.norm());
  }
  for (int i : t.extraneous) {
    const auto& r = t.roots[static_cast<std::size_t>(i)];
    if (r.z.imag() < 0) continue;  // conjugates print once
    std::fprintf(out, "  extraneous root z = %.6g%+.6gi: sigma = %.6g 1/s, omega = %.6g rad/s\n", r.z.real(),
                 r.z.imag(), r.sigma, r.omega);
  }
}

}  // namespace hybridsim::cli
