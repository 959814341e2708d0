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
  for (std::size_t i = 0; i < L.nstates; ++i) cols.push_back(name(names.states, i, "x"));
  for (std::size_t k = 0; k < L.nchannels; ++k)
    for (const char* suffix : {"_raw", "_adc", "_upd"})
      cols.push_back(name(names.channels, k, "ch") + suffix);
  for (std::size_t j = 0; j < L.nfunctions; ++j) cols.push_back(name(names.functions, j, "F"));
  if (L.nfunctions == 1)
    cols.push_back("dac");
  else
    for (std::size_t j = 0; j < L.nfunctions; ++j) cols.push_back("dac_" + name(names.functions, j, "F"));
  return cols;
}

char* put_csv_fields(const FrameLayout& L, const double* row, char* p, char* end) {
  auto put = [&](double v) {
    p = std::to_chars(p, end, v).ptr;
    *p++ = ',';
  };
  for (std::size_t k = 0; k < L.nstates; ++k) put(row[k]);
  const double* raw = row + L.offset(FrameLayout::Raw);
  const double* adc = row + L.offset(FrameLayout::Adc);
  const double* upd = row + L.offset(FrameLayout::Updated);
  for (std::size_t k = 0; k < L.nchannels; ++k) put(raw[k]), put(adc[k]), put(upd[k]);
  const double* fn = row + L.offset(FrameLayout::Function);
  for (std::size_t k = 0; k < 2 * L.nfunctions; ++k) put(fn[k]);
  return p;
}

}  // namespace hybridsim
