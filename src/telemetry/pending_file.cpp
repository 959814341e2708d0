#include "hybridsim/telemetry/pending_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <utility>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

PendingFile::PendingFile(const std::string& path, std::string flag) : path_(path), flag_(std::move(flag)) {
  if (path == "-") {
    fd_ = STDOUT_FILENO;
    in_place_ = true;
    writing_ = path_;
    return;
  }
  // Renaming onto a link would replace the link, not the file it names (which may not
  // exist yet): follow the chain of links to the name that is not one.
  namespace fs = std::filesystem;
  fs::path target = path;
  struct stat st {};
  for (int hops = 0; hops < 40 && lstat(target.c_str(), &st) == 0 && S_ISLNK(st.st_mode); ++hops) {
    std::error_code ec;
    const fs::path to = fs::read_symlink(target, ec);
    if (ec) break;
    target = to.is_absolute() ? to : target.parent_path() / to;
  }
  if (stat(target.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError(flag_ + ": " + path + ": is a directory, not a file to write");
  // A device or FIFO is written in place: renaming over /dev/null would replace the device.
  in_place_ = stat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
  path_ = target.string();
  writing_ = in_place_ ? path_ : path_ + ".partial";
  fd_ =
      ::open(writing_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | (in_place_ ? 0 : O_NOFOLLOW), 0666);
  if (fd_ < 0)
    throw InputError(flag_ + ": " + path + ": cannot open for writing (" + std::strerror(errno) + ")");
}

PendingFile::~PendingFile() {
  if (fd_ > STDOUT_FILENO) ::close(fd_);
  if (!committed_ && !in_place_ && !keep_) ::unlink(writing_.c_str());
}

bool PendingFile::write(const char* p, std::size_t n) {
  if (failed()) return false;
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      error_ = std::string(w < 0 ? std::strerror(errno) : "nothing written");
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    bytes_ += static_cast<std::size_t>(w);
  }
  return true;
}

void PendingFile::truncate(std::size_t n) {
  if (fd_ > STDOUT_FILENO && ::ftruncate(fd_, static_cast<off_t>(n)) == 0) bytes_ = n;
}

bool PendingFile::commit() {
  if (committed_) return !failed();
  if (fd_ > STDOUT_FILENO) {
    if (::close(fd_) != 0 && !failed()) error_ = std::strerror(errno);
    fd_ = -1;
  }
  if (failed()) return false;
  if (!in_place_ && std::rename(writing_.c_str(), path_.c_str()) != 0) {
    error_ = std::string("cannot rename ") + writing_ + " into place: " + std::strerror(errno);
    return false;
  }
  committed_ = true;
  return true;
}

}  // namespace hybridsim
