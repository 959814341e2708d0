#include "output_file.hpp"

#include <filesystem>
#include <iostream>
#include <utility>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"

namespace hybridsim::cli {

OutputFile::OutputFile(const std::string& path, std::string flag) : path_(path), flag_(std::move(flag)) {
  if (path_ == "-") return;
  file_ = std::make_unique<PendingFile>(path_, flag_);
}

std::ostream& OutputFile::stream() { return path_ == "-" ? std::cout : text_; }

std::string OutputFile::try_finish() {
  if (path_ == "-") {
    std::cout.flush();
    return std::cout ? "" : flag_ + ": stdout: write failed";
  }
  const std::string t = text_.str();
  if (file_->write(t.data(), t.size()) && file_->commit()) return "";
  return flag_ + ": " + path_ + ": write failed (" + file_->error() + ")";
}

void OutputFile::finish() {
  const std::string e = try_finish();
  if (!e.empty()) throw RunError(e);
}

}  // namespace hybridsim::cli
