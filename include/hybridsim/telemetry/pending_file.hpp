#pragma once
// An output file that appears under its name only when complete.
#include <sys/types.h>

#include <cstddef>
#include <string>

namespace hybridsim {

/// An output being written: opened at construction (so a bad path fails before any work),
/// written to `<path>.partial` beside the file it will become, and renamed into place by
/// commit(). A file that is a device or a FIFO (/dev/null, a pipe) is written in place,
/// "-" is stdout; a symlink is followed, so the link keeps pointing at the finished file.
/// `<path>.partial` is created exclusively (O_CREAT | O_EXCL | O_NOFOLLOW): a name already
/// there (a stale one of a crashed run, a symlink, a hard link to another file's data) is
/// removed and replaced by a new file, never written through; a directory of that name is
/// an error. Not committed, the partial file is removed at destruction, unless keep_partial()
/// was called (a CSV cut by a full disk keeps its complete rows there).
class PendingFile {
 public:
  /// InputError "FLAG: PATH: cannot open for writing (REASON)".
  PendingFile(const std::string& path, std::string flag);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;

  /// Writes all of [p, p + n); false on a failure (error() says why; nothing more is written).
  bool write(const char* p, std::size_t n);
  /// Bytes written so far (all of them reached the file).
  std::size_t bytes() const { return bytes_; }
  /// Cuts the file back to `n` bytes (a row boundary after a short write).
  void truncate(std::size_t n);
  /// Closes and renames the partial file into place; false (error() says why) if that or
  /// an earlier write failed, and the partial file is then kept when keep_partial() was called.
  bool commit();
  void keep_partial() { keep_ = true; }
  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }
  /// The name it will have, and the name it has while incomplete (the same in place).
  const std::string& path() const { return path_; }
  const std::string& writing_path() const { return writing_; }
  const std::string& flag() const { return flag_; }
  /// The open file (STDOUT_FILENO for "-"; -1 after commit()): for a writer that opens it
  /// again through /proc/self/fd (LCM's log writer takes only a path).
  int fd() const { return fd_; }

 private:
  std::string path_, writing_, flag_, error_;
  int fd_ = -1;
  dev_t dev_ = 0;  // the partial file created, to rename or remove only that one
  ino_t ino_ = 0;
  bool in_place_ = false, committed_ = false, keep_ = false;
  std::size_t bytes_ = 0;
};

}  // namespace hybridsim
