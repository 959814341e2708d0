#include "hybridsim/analysis/measurement.hpp"

#include "hybridsim/spec/errors.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace hybridsim {

namespace {
// Deviations this small against the operating point's value are its rounding (~450 ulps).
constexpr double kRoundingRel = 1e-13;

double amplitude_of(const LoopSpec& spec) {
  double scale = 0;
  auto take = [&](double v) {
    if (std::isfinite(v)) scale = std::max(scale, std::abs(v));
  };
  take(spec.input.amplitude);
  for (const auto& st : spec.patch.states) take(st.initial);
  return scale > 0 ? scale : 1.0;
}

/// Per channel: kDivergenceFactor x the widest table axis that reads the channel (the
/// range the loop's function is defined on) and, with a quantizing ADC, its range;
/// infinity (only a non-finite value diverges) for a channel that neither bounds.
std::vector<double> divergence_bounds_of(const LoopSpec& spec) {
  std::vector<double> scale(spec.channels.size(), 0.0);
  for (const auto& f : spec.functions)
    for (std::size_t ax = 0; ax < f.inputs.size() && ax < f.table.axes().size(); ++ax) {
      const auto& bp = f.table.axes()[ax].breakpoints;
      if (bp.empty() || f.inputs[ax] >= scale.size()) continue;
      scale[f.inputs[ax]] = std::max({scale[f.inputs[ax]], std::abs(bp.front()), std::abs(bp.back())});
    }
  std::vector<double> bound(scale.size(), std::numeric_limits<double>::infinity());
  for (std::size_t c = 0; c < scale.size(); ++c) {
    if (spec.adc.bits > 0 && std::isfinite(spec.adc.range))
      scale[c] = std::max(scale[c], std::abs(spec.adc.range));
    if (scale[c] > 0) bound[c] = ResponseRecorder::kDivergenceFactor * scale[c];
  }
  return bound;
}
}  // namespace

ResponseRecorder::ResponseRecorder(const LoopSpec& spec, std::size_t channel)
    : range_(spec.adc.range), channel_(channel), bounds_(divergence_bounds_of(spec)) {
  if (channel >= spec.channels.size())
    throw InputError("--measure-channel: channel " + std::to_string(channel) + " is out of range: loop " +
                     spec.name + " has " + std::to_string(spec.channels.size()) + " channels (0.." +
                     std::to_string(spec.channels.size() - 1) + ")");
  const double qa = spec.adc.bits > 0 ? 2 * spec.adc.range / std::ldexp(1.0, spec.adc.bits) : 0.0;
  const double qd = spec.dac.bits > 0 ? 2 * spec.dac.range / std::ldexp(1.0, spec.dac.bits) : 0.0;
  const double per_sample = std::sqrt(qa * qa / 12 + spec.adc.noise_rms * spec.adc.noise_rms);
  if (per_sample > 0 || qd > 0) {
    nonlinear_rel_ = per_sample / amplitude_of(spec);
    std::ostringstream os;
    os << "the loop is not the linear one of the theory:";
    if (qa > 0) os << " ADC quantization step " << qa << ",";
    if (spec.adc.noise_rms > 0) os << " ADC noise RMS " << spec.adc.noise_rms << ",";
    if (qd > 0) os << " DAC quantization step " << qd << ",";
    os << " an error of " << nonlinear_rel_
       << " x the initial amplitude per ADC sample that the loop feeds back;"
       << " the response stops decaying as a linear mode near that level and the measured figures differ "
          "from the"
       << " linear theory by more than the fit resolution, which counts only how well this one record fits";
    nonlinear_note_ = os.str();
  }
  // Reserved once: the real-time path never allocates here.
  y_.reserve(static_cast<std::size_t>(
      std::clamp<std::int64_t>(spec.frames(), 1, static_cast<std::int64_t>(kCapacity))));
  // Samples arriving during one thinning: (kCapacity / 2) / kCompactPerFrame frames at
  // stride >= 2.
  if (spec.frames() > static_cast<std::int64_t>(kCapacity))
    side_.reserve(kCapacity / (4 * kCompactPerFrame) + 2);
}

void ResponseRecorder::on_frame(const FrameRecord& r) {
  const auto& d = *r.digital;
  for (std::size_t k = 0; k < d.channels(); ++k) {
    const double v = d.raw(k);
    if (left_range_ < 0 && !(std::abs(v) <= range_)) left_range_ = r.frame;
    if (!(std::abs(v) <= (k < bounds_.size() ? bounds_[k] : std::numeric_limits<double>::infinity()))) {
      diverged_ = r.frame;
      std::ostringstream os;
      os << "diverged at frame " << r.frame << ": channel " << k << " reads " << v
         << ", past the divergence bound " << (k < bounds_.size() ? bounds_[k] : 0.0) << " ("
         << kDivergenceFactor << " x its table range)";
      throw RunError(os.str());
    }
  }
  compact_step();
  if (seen_++ % static_cast<std::int64_t>(stride_) != 0) return;
  const double v = d.raw(channel_) - offset_;
  if (compact_at_ == 0 && y_.size() == kCapacity) {
    // Full: keep the even samples (moved over the next frames), every other frame from now.
    stride_ *= 2;
    compact_at_ = 1;
    if ((seen_ - 1) % static_cast<std::int64_t>(stride_) != 0) return;
  }
  if (compact_at_ != 0) {
    side_.push_back(v);
    return;
  }
  if (y_.size() == y_.capacity())
    y_.reserve(std::min(kCapacity, 2 * y_.capacity()));  // spec.frames() was short
  y_.push_back(v);
}

void ResponseRecorder::compact_step() const {
  if (compact_at_ == 0) return;
  const std::size_t half = kCapacity / 2;
  const std::size_t end = std::min(half, compact_at_ + kCompactPerFrame);
  for (std::size_t i = compact_at_; i < end; ++i) y_[i] = y_[2 * i];
  compact_at_ = end;
  if (end < half) return;
  y_.resize(half);  // shrinks within the reserved capacity
  y_.insert(y_.end(), side_.begin(), side_.end());
  side_.clear();
  compact_at_ = 0;
}

const std::vector<double>& ResponseRecorder::samples() const {
  while (compact_at_ != 0) compact_step();
  return y_;
}

Measurement measure(const std::vector<double>& y, double T, double a, double zeta,
                    const ModeFitOptions& opt) {
  Measurement m;
  ModeFitOptions o = opt;
  // The ideal damped frequency (from the loop description, not the theory) tells the fit
  // which of several significant pairs is the loop's own.
  if (o.s_ideal == 0.0 && o.omega_hint <= 0 && a > 0 && zeta >= 0) {
    // The slower ideal root when the ideal loop itself is overdamped.
    o.s_ideal = zeta < 1 ? std::complex<double>(-zeta * a, a * std::sqrt(1 - zeta * zeta))
                         : std::complex<double>(-a * (zeta - std::sqrt(zeta * zeta - 1)), 0.0);
  }
  const ModeFit f = fit_dominant_mode(y, T, o);
  m.ok = f.ok;
  m.divergent = f.divergent;
  m.oscillatory = f.oscillatory;
  m.diverged_frame = f.diverged_at;
  m.sigma = f.sigma;
  m.omega = f.omega;
  m.samples_used = f.samples_used;
  m.message = f.message;
  m.real_roots = f.real_roots;
  m.a_ideal = a;
  m.omega_ideal = zeta < 1 ? a * std::sqrt(1 - zeta * zeta) : 0.0;
  m.ambiguous = f.ambiguous;
  m.alt_sigma = f.alt_sigma;
  m.alt_omega = f.alt_omega;
  if (f.ok && f.ambiguous) {
    std::ostringstream os;
    os << "two modes are near-equal candidates for the principal one: sigma " << f.sigma << " 1/s, omega "
       << f.omega << " rad/s (reported) and sigma " << f.alt_sigma << " 1/s, omega " << f.alt_omega
       << " rad/s";
    m.message = os.str();
  }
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

Measurement measure(const ResponseRecorder& rec, double T, double a, double zeta, const ModeFitOptions& opt) {
  Measurement m = measure(rec.samples(), T * static_cast<double>(rec.stride()), a, zeta, opt);
  m.stride = rec.stride();
  m.nonlinear_note = rec.nonlinear_note();
  m.nonlinear_rel = rec.nonlinear_rel();
  double peak = 0;
  for (double v : rec.samples()) peak = std::max(peak, std::abs(v));
  if (rec.offset() != 0 && peak <= kRoundingRel * std::abs(rec.offset()) && rec.diverged_at() < 0) {
    // The deviations are within the rounding of the operating point's value: no response.
    std::ostringstream os;
    os << "nothing to measure: the channel stays within " << peak << " of its operating point value "
       << rec.offset() << " (rounding, not a response)";
    m.ok = false;
    m.divergent = false;
    m.message = os.str();
  }
  if (rec.diverged_at() >= 0) {
    m.ok = false;
    m.divergent = true;
    m.diverged_frame = rec.diverged_at();
    m.message = "diverged at frame " + std::to_string(rec.diverged_at()) +
                ": the response passed the divergence bound";
  } else if (m.diverged_frame >= 0) {
    m.diverged_frame *= static_cast<std::int64_t>(rec.stride());  // sample index to frame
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
  if (fig && !m.oscillatory) {
    nlohmann::json rr = nlohmann::json::array();
    for (const RealRoot& r : m.real_roots) rr.push_back({{"z", num(r.z)}, {"sigma", num(r.sigma)}});
    j["real_roots"] = rr;
  } else {
    j["real_roots"] = nullptr;
  }
  j["ambiguous"] = fig && m.ambiguous;
  j["alternative"] = nullptr;
  if (fig && m.ambiguous) {
    j["alternative"] = {
        {"sigma", num(m.alt_sigma)},
        {"omega", num(m.alt_omega)},
        {"zeta_hat", num(-m.alt_sigma / m.a_ideal)},
        {"freq_ratio", m.alt_omega > 0 ? num(m.alt_omega / m.omega_ideal) : nlohmann::json()}};
  }
  j["fit_resolution"] = {{"freq_ratio", osc ? num(m.freq_ratio_uncertainty) : nlohmann::json()},
                         {"zeta_hat", fig ? num(m.zeta_hat_uncertainty) : nlohmann::json()}};
  j["samples_used"] = m.samples_used;
  j["stride"] = m.stride;
  j["linear_theory"] = m.nonlinear_note.empty()
                           ? nlohmann::json()
                           : nlohmann::json{{"departure", m.nonlinear_rel}, {"note", m.nonlinear_note}};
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
    const bool principal =
        static_cast<int>(i) == t.principal ||
        (t.principal >= 0 &&
         std::abs(r.z - std::conj(t.roots[static_cast<std::size_t>(t.principal)].z)) <= 1e-12 * r.abs &&
         r.z.imag() < 0);
    roots.push_back({{"re", r.z.real()},
                     {"im", r.z.imag()},
                     {"abs", r.abs},
                     {"sigma", r.sigma},
                     {"omega", r.omega},
                     {"kind", principal ? "principal" : "extraneous"}});
  }
  j["roots"] = roots;
  j["message"] = t.message.empty() ? nlohmann::json() : nlohmann::json(t.message);
  return j;
}

}  // namespace hybridsim
