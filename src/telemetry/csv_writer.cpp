#include "hybridsim/telemetry/csv_writer.hpp"

#include <charconv>
#include <cstring>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {
constexpr std::size_t kBuffer = 64 * 1024;
}

std::vector<std::string> CsvFrameWriter::columns(const Emulator& em) {
  return csv_columns(FrameLayout::of(em), frame_names(em));
}

CsvFrameWriter::CsvFrameWriter(const std::string& path, const Emulator& em)
    : file_(std::make_unique<PendingFile>(path, "--csv")) {
  layout_ = FrameLayout::of(em);
  row_.resize(layout_.width());
  std::string header;
  for (const auto& c : columns(em)) header += (header.empty() ? "" : ",") + c;
  header += '\n';
  line_.resize(64 * (columns(em).size() + 1));
  // Room for a whole row past the threshold, allocated now: on_frame runs on the
  // real-time digital thread, which must not allocate.
  buf_.resize(kBuffer + line_.size() + header.size());
  std::memcpy(buf_.data(), header.data(), header.size());
  used_ = header.size();
}

CsvFrameWriter::~CsvFrameWriter() {
  if (closed_) return;
  // Not closed: the run was cut short by an exception. Its rows stay in PATH.partial
  // (never under PATH, which would look finished); with no row there is nothing to keep.
  if (rows_buffered_ + rows_written_ == 0) return;
  flush();
  file_->keep_partial();
}

void CsvFrameWriter::flush() {
  if (used_ == 0) return;
  const std::size_t before = file_->bytes();
  if (file_->write(buf_.data(), used_)) {
    rows_written_ += rows_buffered_;
  } else {
    // Keep only whole rows: cut back to the last newline that reached the file.
    const std::size_t written = file_->bytes() - before;
    std::size_t keep = 0;
    std::int64_t lines = 0;
    for (std::size_t k = 0; k < written; ++k)
      if (buf_[k] == '\n') keep = k + 1, ++lines;
    if (header_pending_ && lines > 0) --lines;  // the header's newline
    file_->truncate(before + keep);
    rows_written_ += lines;
    rows_lost_ += rows_buffered_ - lines;
  }
  header_pending_ = false;
  used_ = 0;
  rows_buffered_ = 0;
}

void CsvFrameWriter::on_frame(const FrameRecord& r) {
  if (closed_) return;
  if (file_->failed()) {
    ++rows_lost_;
    return;
  }
  char* p = buf_.data() + used_;
  char* end = buf_.data() + buf_.size();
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
  used_ = static_cast<std::size_t>(p - buf_.data());
  ++rows_buffered_;
  if (used_ >= kBuffer) flush();
}

CsvOutcome CsvFrameWriter::close() {
  if (closed_) return outcome_;
  closed_ = true;
  if (!file_->failed()) flush();
  if (file_->failed()) file_->keep_partial();
  const bool ok = file_->commit();
  outcome_.rows = rows_written_;
  outcome_.rows_lost = rows_lost_;
  outcome_.path = ok ? file_->path() : file_->writing_path();
  if (!ok)
    outcome_.error =
        "--csv: " + file_->path() + ": write failed (" + file_->error() + ") after " +
        std::to_string(rows_written_) + " rows; " + std::to_string(rows_lost_) + " frames lost" +
        (file_->writing_path() != file_->path() ? "; the whole rows are in " + file_->writing_path()
                                                : std::string());
  return outcome_;
}

}  // namespace hybridsim
