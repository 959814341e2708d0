// read_input_file (input_file.hpp): a user's input file read whole, bounded and regular only.
#include "hybridsim/spec/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {

std::string size_text(std::uint64_t bytes) {
  if (bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  if ((bytes + 1) % (1u << 20) == 0) return std::to_string((bytes + 1) >> 20) + " MiB - 1 byte";
  return std::to_string(bytes) + " bytes";
}

/// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string read_input_file(const std::string& path, const std::string& what, std::uint64_t cap) {
  // O_NONBLOCK: opening a FIFO with no writer would otherwise block forever; the type is
  // checked on the open descriptor (not the name) so it cannot change in between.
  Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (f.fd < 0) {
    const int err = errno;
    throw InputError(path + ": cannot open " + what + " (" + std::strerror(err) + ")");
  }
  struct stat st {};
  if (::fstat(f.fd, &st) != 0)
    throw InputError(path + ": cannot read " + what + " (" + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, not a " + what);
  if (S_ISFIFO(st.st_mode))
    throw InputError(path + ": is a FIFO (named pipe), not a " + what + "; give a regular file");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode))
    throw InputError(path + ": is a device, not a " + what + "; give a regular file");
  if (!S_ISREG(st.st_mode)) throw InputError(path + ": is not a regular file, not a " + what);
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > cap)
    throw InputError(path + ": " + what + " is " + std::to_string(size) + " bytes, over the cap of " +
                     size_text(cap) + " for a " + what);
  std::string text(static_cast<std::size_t>(size), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t r = ::read(f.fd, text.data() + got, text.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw InputError(path + ": cannot read " + what + " (" + std::strerror(errno) + ")");
    if (r == 0) break;  // shrank while read: keep what is there
    got += static_cast<std::size_t>(r);
  }
  text.resize(got);
  // Grown while read: whatever is past the size fstat gave is not read, so the cap holds.
  return text;
}

}  // namespace hybridsim
