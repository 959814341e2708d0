#include "hybridsim/telemetry/csv_writer.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

std::vector<std::string> CsvFrameWriter::columns(const Emulator& em) {
  return csv_columns(FrameLayout::of(em), frame_names(em));
}

CsvFrameWriter::CsvFrameWriter(const std::string& path, const Emulator& em) : path_(path) {
  if (path == "-") {
    f_ = stdout;
  } else {
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw InputError("--csv: " + path + ": " + std::strerror(errno));
    owned_ = true;
  }
  layout_ = FrameLayout::of(em);
  row_.resize(layout_.width());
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
  layout_.pack(r, row_.data());
  p = put_csv_fields(layout_, row_.data(), p, end);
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
