#include "plotting.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>

#include "hybridsim/spec/errors.hpp"

extern char** environ;

namespace hybridsim::cli {

namespace fs = std::filesystem;

namespace {

// $env_var, next to the executable (build trees inside the source tree, an installed
// share/hybridsim), or the source tree this was built from.
fs::path find_tool(const std::string& name, const char* env_var) {
  if (const char* env = std::getenv(env_var)) return env;
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = exe.parent_path();
    candidates = {dir / "../tools" / name, dir / "../../tools" / name, dir / "../share/hybridsim" / name};
  }
  // __FILE__ is src/cli/plotting.cpp of the source tree.
  const fs::path src = fs::path(__FILE__).parent_path().parent_path().parent_path();
  candidates.push_back(src / "tools" / name);
  for (const auto& c : candidates)
    if (fs::exists(c, ec)) return fs::weakly_canonical(c, ec);
  return {};
}

std::string extension_of(const std::string& path) {
  const std::string e = fs::path(path).extension().string();
  return e == ".svg" || e == ".png" || e == ".pdf" ? e : std::string();
}

// The temporary name the tool writes: beside the output (so the rename stays on one file
// system) and with its extension (matplotlib picks the format from it).
std::string temp_name(const std::string& output) {
  const fs::path out(output);
  std::string name = ".";
  name += out.stem().string();
  name += ".tmp-";
  name += std::to_string(getpid());
  name += out.extension().string();
  return (out.parent_path() / name).string();
}

}  // namespace

int spawn(const std::vector<std::string>& args, bool silent) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (silent) {
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return 127;
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) return 127;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

Plotter check_plotting(const std::string& output, const std::string& flag, const std::string& tool_name,
                       const char* env_var) {
  if (output.empty() || output == "-") throw InputError(flag + ": needs a file name");
  if (extension_of(output).empty())
    throw InputError(flag + ": '" + output + "': the name must end in .svg, .png or .pdf (the format)");
  {
    // Writable: create and remove the temporary name the figure will be written under.
    const std::string probe = temp_name(output);
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd < 0)
      throw InputError(flag + ": cannot write '" + output +
                       "': " + std::error_code(errno, std::generic_category()).message());
    ::close(fd);
    ::unlink(probe.c_str());
    std::error_code ec;
    if (fs::is_directory(output, ec)) throw InputError(flag + ": '" + output + "' is a directory");
  }
  Plotter p;
  p.output = output;
  p.tool = find_tool(tool_name, env_var);
  if (p.tool.empty())
    throw RunError(flag + ": tools/" + tool_name + " not found (set " + env_var + " to its path)");
  // The interpreter: $HYBRIDSIM_PYTHON if set, else the first of python3 (PATH) and
  // /usr/bin/python3 (where Debian's python3-matplotlib lives, when PATH holds another
  // python3) that has matplotlib.
  std::vector<std::string> pythons;
  if (const char* env = std::getenv("HYBRIDSIM_PYTHON"))
    pythons = {env};
  else
    pythons = {"python3", "/usr/bin/python3"};
  for (const auto& py : pythons)
    if (spawn({py, "-c", "import matplotlib"}, true) == 0) {
      p.python = py;
      return p;
    }
  throw RunError(flag +
                 ": needs python3 with matplotlib: install the Debian package python3-matplotlib "
                 "(tools/install-deps installs it)");
}

void make_plot(const Plotter& p, const std::vector<std::string>& inputs, const std::string& flag) {
  const std::string tmp = temp_name(p.output);
  std::vector<std::string> args{p.python, p.tool.string()};
  args.insert(args.end(), inputs.begin(), inputs.end());
  args.push_back(tmp);
  const int rc = spawn(args, false);
  std::error_code ec;
  if (rc != 0) {
    fs::remove(tmp, ec);
    throw RunError(flag + ": " + p.tool.string() + " failed (exit " + std::to_string(rc) + ")");
  }
  fs::rename(tmp, p.output, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw RunError(flag + ": cannot rename the figure to '" + p.output + "': " + ec.message());
  }
}

}  // namespace hybridsim::cli
