#include "output_file.hpp"

#include <iostream>
#include <utility>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

OutputFile::OutputFile(const std::string& path, std::string flag) : path_(path), flag_(std::move(flag)) {
  if (path_ == "-") return;
  file_.open(path_);
  if (!file_) throw InputError(flag_ + ": " + path_ + ": cannot open for writing");
}

std::ostream& OutputFile::stream() { return path_ == "-" ? std::cout : file_; }

void OutputFile::finish() {
  std::ostream& s = stream();
  s.flush();
  if (!s) throw RunError(flag_ + ": " + (path_ == "-" ? "stdout" : path_) + ": write failed");
}

}  // namespace hybridsim::cli
