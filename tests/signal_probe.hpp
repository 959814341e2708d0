#pragma once
// Starts `hybridsim ARGS` with SIGINT/SIGTERM/SIGHUP at their defaults and LCM on memq://,
// waits until the command has installed its stop handlers (SigCgt in /proc/PID/status) and
// `settle_s` more, sends a signal and measures the time from the signal to the exit. A
// command still running 20 s after the signal is killed (code 137, the test fails on it):
// a test of a hang never hangs itself.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace sigprobe {

/// What a signalled run did.
struct Outcome {
  int code = -1;  ///< exit code, 128 + N for a death by signal N
  double signal_to_exit_ms = -1;
  bool handlers_seen = false;  ///< the handler of `sig` was installed before it was sent
  std::string dir;             ///< the run's directory: out, err, and its own files
  std::string err() const {
    std::ifstream f(dir + "/err");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
};

/// true once PID catches `sig` (its bit in SigCgt), false after `within_s`.
inline bool catches(pid_t pid, int sig, double within_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < within_s) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
      if (line.rfind("SigCgt:", 0) == 0) {
        const unsigned long long mask = std::strtoull(line.c_str() + 7, nullptr, 16);
        if (mask & (1ULL << (sig - 1))) return true;
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// Starts hybridsim with `args` (an argument "DIR/x" becomes the file x of `dir`), its stdout
/// and stderr in dir/out and dir/err, SIGINT/SIGTERM/SIGHUP/SIGPIPE at their defaults
/// whatever the test runner ignores, LCM on memq://. -1 when it cannot be started.
inline pid_t spawn(const std::vector<std::string>& args, const std::string& dir) {
  std::vector<std::string> a{HYBRIDSIM_CLI};
  for (const auto& x : args) a.push_back(x.rfind("DIR/", 0) == 0 ? dir + x.substr(3) : x);
  std::vector<char*> argv;
  for (auto& x : a) argv.push_back(x.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, (dir + "/out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, (dir + "/err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  sigset_t def;
  sigemptyset(&def);
  for (int k : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) sigaddset(&def, k);
  posix_spawnattr_setsigdefault(&at, &def);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGDEF);
  std::vector<std::string> env_s{"LCM_DEFAULT_URL=memq://"};
  for (char** e = environ; *e; ++e)
    if (std::string(*e).rfind("LCM_DEFAULT_URL=", 0) != 0) env_s.push_back(*e);
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, argv[0], &fa, &at, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  return spawned == 0 ? pid : -1;
}

/// Waits for `pid`'s exit, killing it 20 s after `sent`; its exit code (128 + N for a death
/// by signal N) and, in `ms`, the time from `sent` to the exit.
inline int wait_exit(pid_t pid, std::chrono::steady_clock::time_point sent, double& ms) {
  int st = 0;
  for (;;) {
    if (waitpid(pid, &st, WNOHANG) == pid) break;
    if (std::chrono::steady_clock::now() - sent > std::chrono::seconds(20)) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count();
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// Runs hybridsim with `args` (an argument "DIR/x" becomes a file in the run's directory),
/// sends `sig` once it handles it and `settle_s` passed, and waits for its exit.
inline Outcome signal_run(const std::vector<std::string>& args, int sig, double settle_s,
                          const std::string& name) {
  Outcome o;
  o.dir = "/tmp/hybridsim-sig-" + name + "-" + std::to_string(::getpid());
  std::system(("rm -rf " + o.dir + " && mkdir -p " + o.dir).c_str());
  const pid_t pid = spawn(args, o.dir);
  if (pid < 0) return o;
  o.handlers_seen = catches(pid, sig, 60);
  std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
  const auto sent = std::chrono::steady_clock::now();
  kill(pid, sig);
  o.code = wait_exit(pid, sent, o.signal_to_exit_ms);
  return o;
}

}  // namespace sigprobe
