#include "hybridsim/telemetry/csv_writer.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

std::vector<std::string> CsvFrameWriter::columns(const Emulator& em) {
  const auto& spec = em.spec();
  std::vector<std::string> cols = {"frame", "t"};
  for (const auto& s : spec.patch.states) cols.push_back(s.name);
  for (std::size_t i = spec.patch.n(); i < em.model().states(); ++i)
    cols.push_back("w_" + spec.channels[i - spec.patch.n()].name);  // filtered-differentiator states
  for (const auto& c : spec.channels) {
    cols.push_back(c.name + "_raw");
    cols.push_back(c.name + "_adc");
    cols.push_back(c.name + "_upd");
  }
  for (const auto& f : spec.functions) cols.push_back(f.table.name());
  if (spec.functions.size() == 1) {
    cols.push_back("dac");
  } else {
    for (const auto& f : spec.functions) cols.push_back("dac_" + f.table.name());
  }
  return cols;
}

CsvFrameWriter::CsvFrameWriter(const std::string& path, const Emulator& em) : path_(path) {
  if (path == "-") {
    f_ = stdout;
  } else {
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw InputError("--csv: " + path + ": " + std::strerror(errno));
    owned_ = true;
  }
  states_ = em.model().states();
  std::string header;
  for (const auto& c : columns(em)) header += (header.empty() ? "" : ",") + c;
  header += '\n';
  std::fputs(header.c_str(), f_);
  line_.resize(64 * (columns(em).size() + 1));
}

CsvFrameWriter::~CsvFrameWriter() {
  if (f_ && owned_) std::fclose(f_);
}

void CsvFrameWriter::on_frame(const FrameRecord& r) {
  char* p = line_.data();
  char* end = p + line_.size();
  auto put = [&](double v) {
    p = std::to_chars(p, end, v).ptr;
    *p++ = ',';
  };
  p = std::to_chars(p, end, r.frame).ptr;
  *p++ = ',';
  put(r.t);
  for (std::size_t i = 0; i < states_; ++i) put(r.state[i]);
  const auto& d = *r.digital;
  for (std::size_t k = 0; k < d.channels(); ++k) {
    put(d.raw(k));
    put(d.adc(k));
    put(d.updated(k));
  }
  for (std::size_t j = 0; j < d.functions(); ++j) put(d.function_value(j));
  for (std::size_t j = 0; j < d.functions(); ++j) put(r.dac[j]);
  p[-1] = '\n';
  std::fwrite(line_.data(), 1, static_cast<std::size_t>(p - line_.data()), f_);
}

void CsvFrameWriter::close() {
  if (!f_) return;
  const bool bad = std::fflush(f_) != 0 || std::ferror(f_);
  if (owned_) std::fclose(f_);
  f_ = nullptr;
  if (bad) throw RunError("--csv: " + path_ + ": write failed");
}

}  // namespace hybridsim
