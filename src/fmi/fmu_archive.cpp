#include "fmu_archive.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include <zip.h>

#include "hybridsim/fmi/fmu_model.hpp"

namespace hybridsim::fmi {

namespace {

// An FMU larger than this is refused rather than unpacked (a zip bomb, or not an FMU).
constexpr zip_uint64_t kMaxEntryBytes = zip_uint64_t{1} << 31;

zip_t* as_zip(void* z) { return static_cast<zip_t*>(z); }

// Unpack directories still present at exit (a run that ends by exit()).
std::mutex& dirs_mutex() {
  static std::mutex m;
  return m;
}
std::set<std::string>& live_dirs() {
  static std::set<std::string> d;
  return d;
}
void remove_all_at_exit() {
  std::lock_guard<std::mutex> lock(dirs_mutex());
  for (const auto& d : live_dirs()) {
    std::error_code ec;
    std::filesystem::remove_all(d, ec);
  }
  live_dirs().clear();
}

// An entry name that would land outside the unpack directory.
bool unsafe(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos) return true;
  for (const auto& part : std::filesystem::path(name))
    if (part == "..") return true;
  return false;
}

}  // namespace

FmuArchive::FmuArchive(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw FmuError(path + ": no such FMU file");
  int err = 0;
  // Not ZIP_CHECKCONS: libarchive's zips (cmake -E tar) fail its check; each entry's CRC is
  // checked when it is read.
  zip_ = zip_open(path.c_str(), ZIP_RDONLY, &err);
  if (!zip_) {
    zip_error_t ze;
    zip_error_init_with_code(&ze, err);
    const std::string why = zip_error_strerror(&ze);
    zip_error_fini(&ze);
    throw FmuError(path + ": not a readable FMU archive (zip: " + why + ")");
  }
}

FmuArchive::~FmuArchive() {
  if (zip_) zip_discard(as_zip(zip_));
}

std::vector<std::string> FmuArchive::names() const {
  std::vector<std::string> out;
  const zip_int64_t n = zip_get_num_entries(as_zip(zip_), 0);
  for (zip_int64_t i = 0; i < n; ++i)
    if (const char* name = zip_get_name(as_zip(zip_), static_cast<zip_uint64_t>(i), 0))
      out.emplace_back(name);
  return out;
}

bool FmuArchive::contains(const std::string& name) const {
  return zip_name_locate(as_zip(zip_), name.c_str(), 0) >= 0;
}

std::string FmuArchive::read(const std::string& name) const {
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(as_zip(zip_), name.c_str(), 0, &st) != 0)
    throw FmuError(path_ + ": the archive has no " + name);
  if (!(st.valid & ZIP_STAT_SIZE) || st.size > kMaxEntryBytes)
    throw FmuError(path_ + ": " + name + " is too large to unpack");
  zip_file_t* f = zip_fopen(as_zip(zip_), name.c_str(), 0);
  if (!f) throw FmuError(path_ + ": cannot read " + name + " (zip: " + zip_strerror(as_zip(zip_)) + ")");
  std::string data(static_cast<std::size_t>(st.size), '\0');
  zip_uint64_t got = 0;
  while (got < st.size) {
    const zip_int64_t r = zip_fread(f, data.data() + got, st.size - got);
    if (r <= 0) {
      const std::string why = r < 0 ? zip_file_strerror(f) : "ends early";
      zip_fclose(f);
      throw FmuError(path_ + ": " + name + " is damaged (zip: " + why + ")");
    }
    got += static_cast<zip_uint64_t>(r);
  }
  // The CRC is checked when the whole entry has been read, at close.
  if (zip_fclose(f) != 0) throw FmuError(path_ + ": " + name + " is damaged (CRC error)");
  return data;
}

void FmuArchive::extract(const std::string& prefix, const std::string& dir) const {
  for (const auto& name : names()) {
    if (name.compare(0, prefix.size(), prefix) != 0 || name.back() == '/') continue;
    if (unsafe(name)) throw FmuError(path_ + ": entry '" + name + "' would unpack outside its directory");
    const std::filesystem::path out = std::filesystem::path(dir) / name;
    std::filesystem::create_directories(out.parent_path());
    const std::string data = read(name);
    std::ofstream os(out, std::ios::binary);
    os.write(data.data(), static_cast<std::streamsize>(data.size()));
    if (!os) throw FmuError(path_ + ": cannot unpack " + name + " into " + dir);
  }
}

std::string make_private_dir() {
  const char* tmp = std::getenv("TMPDIR");
  std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/hybridsim-fmu-XXXXXX";
  if (!mkdtemp(templ.data()))
    throw FmuError("cannot create a directory to unpack the FMU in (" + templ + ")");
  // The registry exists before the handler is registered, so it outlives the handler.
  static const bool registered = (dirs_mutex(), live_dirs(), std::atexit(remove_all_at_exit), true);
  (void)registered;
  std::lock_guard<std::mutex> lock(dirs_mutex());
  live_dirs().insert(templ);
  return templ;
}

void remove_private_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::lock_guard<std::mutex> lock(dirs_mutex());
  live_dirs().erase(dir);
}

}  // namespace hybridsim::fmi
