#pragma once
// The zip archive of an FMU (libzip): entries read whole, CRC-checked, and unpacked into a
// private directory that is removed when its owner goes, or at exit.
#include <memory>
#include <string>
#include <vector>

namespace hybridsim::fmi {

/// An open FMU archive. Throws FmuError "PATH: ..." for a file that is not a readable zip.
class FmuArchive {
 public:
  explicit FmuArchive(const std::string& path);
  ~FmuArchive();
  FmuArchive(const FmuArchive&) = delete;
  FmuArchive& operator=(const FmuArchive&) = delete;

  /// The entries' names.
  std::vector<std::string> names() const;
  bool contains(const std::string& name) const;
  /// Entry `name` whole; throws FmuError when it is missing or does not read back intact.
  std::string read(const std::string& name) const;
  /// Writes every entry under `prefix` ("binaries/linux64/", "resources/") below `dir`.
  void extract(const std::string& prefix, const std::string& dir) const;

 private:
  std::string path_;
  void* zip_ = nullptr;
};

/// A fresh private directory (mode 0700) for one FMU's files; removed with remove_private_dir
/// or, when still there, at exit.
std::string make_private_dir();
void remove_private_dir(const std::string& dir);

}  // namespace hybridsim::fmi
