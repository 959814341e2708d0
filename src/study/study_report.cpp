#include "hybridsim/study/study_report.hpp"

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "hybridsim/telemetry/report.hpp"
#include "hybridsim/theory/paper_reference.hpp"

namespace hybridsim {

// Each mode's hybrid root is the continuation's (PreparedLoop::tracked), not the root
// nearest e^{sT}: past a few per cent of error an extraneous root (a filter pole, a root
// near -1) can sit nearer than the mode's own.
std::vector<ModePair> pair_modes(const PreparedLoop& p) {
  std::vector<ModePair> out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& s : p.full_theory.ideal_roots) {
    if (s.imag() < 0) continue;  // one of each conjugate pair
    ModePair mp{s, {nan, nan}, nan};
    // The mode of this root: modes hold the same roots (real ones with Im cut to 0).
    std::size_t k = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < p.modes.size(); ++i)
      if (const double d = std::abs(p.modes[i].s - s); d < best) best = d, k = i;
    const int r = k < p.tracked.root.size() ? p.tracked.root[k] : -1;
    if (r >= 0) {
      const ZRoot& z = p.tracked.theory.roots[static_cast<std::size_t>(r)];
      mp.s_hat = {z.sigma, std::abs(z.omega)};
      mp.z_abs = z.abs;
    }
    out.push_back(mp);
  }
  return out;
}

double mode_zeta(std::complex<double> s) { return std::abs(s) > 0 ? -s.real() / std::abs(s) : 1.0; }

namespace {

nlohmann::json paper_json(const std::optional<PaperFigures>& p) {
  if (!p) return nullptr;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"source", p->source},
          {"freq_ratio", num(p->freq_ratio)},
          {"zeta_hat", num(p->zeta_hat)},
          {"note", p->note}};
}

// The theory's verdict and accuracy on top of theory_exact_json: the stability verdict
// with its marginal band, each root's condition number, and a split pair's real roots.
nlohmann::json exact_json(const TheoryResult& t) {
  nlohmann::json j = theory_exact_json(t);
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  j["stability"] = stability_verdict(t);
  j["marginal_band"] = t.marginal_band;
  j["max_abs_root_error"] = num(t.max_abs_root_error);
  j["oscillatory"] = t.oscillatory;
  const std::vector<double> cond = root_conditions(t);
  for (std::size_t i = 0; i < cond.size() && i < j["roots"].size(); ++i)
    j["roots"][i]["condition"] = num(cond[i]);
  if (t.split) {
    j["freq_ratio"] = nullptr;
    nlohmann::json rr = nlohmann::json::array();
    for (int i : t.real_roots) {
      rr.push_back({{"z", t.roots[static_cast<std::size_t>(i)].z.real()},
                    {"sigma", t.roots[static_cast<std::size_t>(i)].sigma}});
      // Both roots the pair split into are the pair's, not extraneous.
      if (static_cast<std::size_t>(i) < j["roots"].size())
        j["roots"][static_cast<std::size_t>(i)]["kind"] = "principal";
    }
    j["real_roots"] = std::move(rr);
  }
  return j;
}

nlohmann::json modes_json(const std::vector<ModePair>& modes) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& m : modes) {
    nlohmann::json hybrid;  // null: no root left for the mode
    if (std::isfinite(m.s_hat.real()))
      hybrid = {{"sigma", m.s_hat.real()},
                {"omega", m.s_hat.imag()},
                {"wn", std::abs(m.s_hat)},
                {"zeta", mode_zeta(m.s_hat)},
                {"abs_z", m.z_abs}};
    a.push_back(
        {{"continuous",
          {{"sigma", m.s.real()}, {"omega", m.s.imag()}, {"wn", std::abs(m.s)}, {"zeta", mode_zeta(m.s)}}},
         {"hybrid", hybrid}});
  }
  return a;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& M) {
  nlohmann::json a = nlohmann::json::array();
  for (long i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (long j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    a.push_back(row);
  }
  return a;
}

nlohmann::json point_json(const LoopSpec& spec, const OperatingPoint& op) {
  const EquationModel& m = *spec.patch.equations;
  nlohmann::json j = {{"how", op.how}, {"iterations", op.iterations}};
  for (std::size_t i = 0; i < m.states.size(); ++i) {
    j["states"][m.states[i]] = op.x[i];
    j["xdot"][m.states[i]] = op.xdot[i];
  }
  for (std::size_t i = 0; i < m.parameters.size(); ++i) j["parameters"][m.parameters[i].first] = op.params[i];
  for (std::size_t k = 0; k < spec.channels.size(); ++k)
    j["channels"][spec.channels[k].name] = op.channels[k];
  for (std::size_t i = 0; i < m.dacs.size(); ++i) j["dacs"][m.dacs[i]] = op.u[i];
  return j;
}

}  // namespace

nlohmann::json theory_json(const LoopSpec& spec, const TheoryResult& t) {
  return {{"exact", exact_json(t)},
          {"series", paper_json(paper_series(spec))},
          {"paper", paper_json(paper_quote(spec))}};
}

nlohmann::json theory_document(const LoopSpec& spec, const PreparedLoop& p) {
  nlohmann::json j;
  j["config"] = config_json(spec);
  if (!spec.patch.equations) {
    j["theory"] = theory_json(spec, p.full_theory);
    return j;
  }
  const LoopSpec& lin = p.linear;
  j["operating_point"] = point_json(spec, *p.op);
  j["linearisation"] = {{"A", matrix_json(lin.patch.A)},
                        {"B", matrix_json(lin.patch.B)},
                        {"E", matrix_json(lin.patch.E)},
                        {"max_relative_error", p.linearisation.max_relative_error},
                        {"warnings", p.linearisation.warnings}};
  for (const auto& c : lin.channels) j["linearisation"]["channels"][c.name] = matrix_json(c.row)[0];
  j["modes"] = modes_json(pair_modes(p));
  j["theory"] = theory_json(lin, p.full_theory);
  return j;
}

nlohmann::json run_document(const LoopRun& run, const RunStats& r, const RunVerdict& v) {
  const PreparedLoop& p = run.prepared();
  const LoopSpec& spec = run.emulator().spec();
  nlohmann::json summary = summary_json(spec, r);
  if (!v.diverged.empty()) summary["run"]["error"] = v.diverged;
  // The signal that stopped it is the caller's to name (the CLI's mark_stop).
  summary["run"]["stopped_by_signal"] = r.stopped_by_signal;
  summary["run"]["signal"] = nullptr;
  summary["measured"] = measured_json(v.measured);
  // Beside "measured" (not in it): `analyze LOG` reproduces "measured" from the log alone.
  summary["measured_from"] = {
      {"channel", {{"index", p.channel}, {"name", spec.channels[p.channel].name}}},
      {"mode", p.mode ? nlohmann::json{{"number", p.mode->number},
                                       {"name", p.mode->name()},
                                       {"s", {{"re", p.mode->s.real()}, {"im", p.mode->s.imag()}}}}
                      : nlohmann::json("dominant")}};
  if (!v.note.empty()) summary["measured"]["note"] = v.note;
  summary["theory"] = theory_json(p.linear, p.theory);
  return summary;
}

}  // namespace hybridsim
