#include "hybridsim/theory/paper_reference.hpp"

#include <cmath>

#include "hybridsim/theory/closed_forms.hpp"

namespace hybridsim {

namespace {

enum class Case { None, NoUpdate, Update };

Case paper_case(const LoopSpec& s) {
  if (!std::isfinite(s.a) || !std::isfinite(s.zeta) || s.zeta >= 1) return Case::None;
  if (!s.adc.sample_hold && s.adc.conversion_time_s > 0) return Case::None;
  if (std::abs(s.dac_delay() - s.frame()) > 1e-12 * s.frame()) return Case::None;
  if (!s.update.enabled) return Case::NoUpdate;
  if (s.update.derivative == Derivative::Analog &&
      std::abs(s.horizon() - 1.5 * s.frame()) <= 1e-12 * s.frame())
    return Case::Update;
  return Case::None;
}

// aT is usually typed with --aT, or as a frame rounded to a few digits.
bool near(double v, double want) { return std::abs(v - want) <= 1e-6 * want; }

}  // namespace

std::optional<PaperFigures> paper_series(const LoopSpec& s) {
  const double aT = s.a * s.frame();
  switch (paper_case(s)) {
    case Case::NoUpdate:
      return PaperFigures{"series 3.3/3.4", closed_forms::series_freq_ratio_no_update(s.zeta, aT),
                          closed_forms::series_zeta_hat_no_update(s.zeta, aT), "first order in aT"};
    case Case::Update:
      return PaperFigures{"series 4.1/4.2", closed_forms::series_freq_ratio_update(s.zeta, aT),
                          closed_forms::series_zeta_hat_update(s.zeta, aT), "second order in aT"};
    case Case::None:
      break;
  }
  return std::nullopt;
}

std::optional<PaperFigures> paper_quote(const LoopSpec& s) {
  const Case c = paper_case(s);
  if (c == Case::None || !near(s.zeta, 0.2)) return std::nullopt;
  const double aT = s.a * s.frame();
  if (c == Case::NoUpdate && near(aT, 0.1))
    return PaperFigures{
        "paper's text", 1.02, 0.13,
        "\"frequency is 2% high, damping ratio 0.13\": the damping agrees, the frequency agrees with "
        "neither the series nor the exact roots (docs/theory.md)"};
  if (c == Case::Update && near(aT, 0.1))
    return PaperFigures{
        "paper's text", 1 - 0.0027, 0.205,
        "\"frequency 0.27% low, damping 0.205\": the damping agrees, the frequency is high, not low "
        "(docs/theory.md)"};
  if (c == Case::NoUpdate && near(aT, 0.01))
    return PaperFigures{"paper's text", std::numeric_limits<double>::quiet_NaN(), 0.2 - 0.0064,
                        "\"damping ratio error of -0.0064 or 3.2%\""};
  return std::nullopt;
}

}  // namespace hybridsim
