#include "hybridsim/telemetry/frame_layout.hpp"

#include <charconv>

namespace hybridsim {

FrameLayout FrameLayout::of(const Emulator& em) {
  return {em.model().states(), em.spec().channels.size(), em.spec().functions.size()};
}

void FrameLayout::pack(const FrameRecord& r, double* v) const {
  for (std::size_t k = 0; k < nstates; ++k) *v++ = r.state[k];
  const DigitalComputer& d = *r.digital;
  for (std::size_t k = 0; k < nchannels; ++k) *v++ = d.raw(k);
  for (std::size_t k = 0; k < nchannels; ++k) *v++ = d.adc(k);
  for (std::size_t k = 0; k < nchannels; ++k) *v++ = d.updated(k);
  for (std::size_t j = 0; j < nfunctions; ++j) *v++ = d.function_value(j);
  for (std::size_t j = 0; j < nfunctions; ++j) *v++ = r.dac[j];
}

void FrameLayout::unpack(const double* row, const std::array<std::vector<double>*, kParts>& parts) const {
  for (int p = State; p < kParts; ++p) {
    const std::size_t n = size(static_cast<Part>(p));
    parts[static_cast<std::size_t>(p)]->assign(row, row + n);
    row += n;
  }
}

FrameNames frame_names(const Emulator& em) {
  const auto& spec = em.spec();
  FrameNames n;
  for (const auto& s : spec.patch.states) n.states.push_back(s.name);
  for (std::size_t i = spec.patch.n(); i < em.model().states(); ++i)
    n.states.push_back("w_" + spec.channels[i - spec.patch.n()].name);  // filtered-differentiator states
  for (const auto& c : spec.channels) n.channels.push_back(c.name);
  for (const auto& f : spec.functions) n.functions.push_back(f.table.name());
  return n;
}

std::vector<std::string> csv_columns(const FrameLayout& L, const FrameNames& names) {
  auto name = [](const std::vector<std::string>& v, std::size_t k, const char* fallback) {
    if (k < v.size()) return v[k];
    std::string s = fallback;
    return s.append(std::to_string(k));
  };
  std::vector<std::string> cols = {"frame", "t"};
  for (std::size_t f = 0; f < L.width(); ++f) {
    const auto [part, k] = L.csv_field(f);
    switch (part) {
      case FrameLayout::State:
        cols.push_back(name(names.states, k, "x"));
        break;
      case FrameLayout::Raw:
        cols.push_back(name(names.channels, k, "ch") + "_raw");
        break;
      case FrameLayout::Adc:
        cols.push_back(name(names.channels, k, "ch") + "_adc");
        break;
      case FrameLayout::Updated:
        cols.push_back(name(names.channels, k, "ch") + "_upd");
        break;
      case FrameLayout::Function:
        cols.push_back(name(names.functions, k, "F"));
        break;
      default:  // Dac
        cols.push_back(L.nfunctions == 1 ? std::string("dac") : "dac_" + name(names.functions, k, "F"));
        break;
    }
  }
  return cols;
}

char* put_csv_fields(const FrameLayout& L, const double* row, char* p, char* end) {
  for (std::size_t f = 0; f < L.width(); ++f) {
    p = std::to_chars(p, end, row[L.index(L.csv_field(f))]).ptr;
    *p++ = ',';
  }
  return p;
}

}  // namespace hybridsim
