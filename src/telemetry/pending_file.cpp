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

namespace {

// The temporary file, created by this open and no other (O_CREAT | O_EXCL, which also
// refuses a symlink, dangling or not): whatever has the name already (a stale PATH.partial
// of a crashed run, a symlink to another file, a hard link sharing another name's data) is
// never written through. Its name is removed (not the file a symlink names, nor the other
// names of a hard-linked file) and a file of our own made in its place, so a crashed run
// does not block the next one. A directory of that name is not removed: EISDIR.
int create_fresh(const std::string& p) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
    struct stat st {};
    if (::lstat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
      errno = EISDIR;
      return -1;
    }
    if (::unlink(p.c_str()) != 0 && errno != ENOENT) return -1;
  }
  errno = EEXIST;  // something keeps making the name again
  return -1;
}

}  // namespace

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
  fd_ = in_place_ ? ::open(writing_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666)
                  : create_fresh(writing_);
  if (fd_ < 0) {
    const int e = errno;
    throw InputError(flag_ + ": " + path + ": cannot open for writing (" +
                     (!in_place_ && e == EISDIR ? writing_ + " is a directory" : std::strerror(e)) + ")");
  }
  if (!in_place_) {
    struct stat mine {};
    if (::fstat(fd_, &mine) == 0) dev_ = mine.st_dev, ino_ = mine.st_ino;
  }
}

PendingFile::~PendingFile() {
  if (fd_ > STDOUT_FILENO) ::close(fd_);
  // Only our own file: the name may have been taken by another since.
  struct stat st {};
  if (!committed_ && !in_place_ && !keep_ && ::lstat(writing_.c_str(), &st) == 0 && st.st_dev == dev_ &&
      st.st_ino == ino_)
    ::unlink(writing_.c_str());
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
  // Renamed only while the name is still the file written: not one put in its place since.
  struct stat st {};
  if (!in_place_ && (::lstat(writing_.c_str(), &st) != 0 || st.st_dev != dev_ || st.st_ino != ino_)) {
    error_ = writing_ + " was removed or replaced while it was written";
    return false;
  }
  if (!in_place_ && std::rename(writing_.c_str(), path_.c_str()) != 0) {
    error_ = std::string("cannot rename ") + writing_ + " into place: " + std::strerror(errno);
    return false;
  }
  committed_ = true;
  return true;
}

}  // namespace hybridsim
