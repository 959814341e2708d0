#pragma once
// Helpers of the LCM tests: a private network namespace for udpm:// (never the host
// network), a paced frame loop standing in for the real-time runner, temp files.
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"
#include "hybridsim/analysis/measurement.hpp"

extern char** environ;

namespace lcmtest {

/// A fresh temp directory (removed by the caller if it likes; /tmp is fine in CI).
inline std::string temp_dir() {
  char tmpl[] = "/tmp/hybridsim-lcm-XXXXXX";
  const char* d = mkdtemp(tmpl);
  return d ? d : "/tmp";
}

/// Result of run_in_netns.
struct NetnsResult {
  bool permitted = false;  ///< false: no namespace could be made (not root, or no CAP_SYS_ADMIN)
  std::string why;         ///< when not permitted
  int code = -1;           ///< the body's exit code
};

/// Runs `body` in a forked child inside a new, private network namespace whose only
/// interface is loopback with multicast on and a route for 224.0.0.0/4 (exactly what
/// /work/shared/tools/netns-run sets up), so udpm:// traffic cannot leave it. The body's
/// return value is the child's exit code.
inline NetnsResult run_in_netns(const std::function<int()>& body) {
  NetnsResult r;
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    r.why = std::string("fork: ") + std::strerror(errno);
    return r;
  }
  if (pid == 0) {
    if (unshare(CLONE_NEWNET) != 0) _exit(77);
    if (std::system("ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo") !=
        0)
      _exit(78);
    int code = 1;
    try {
      code = body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "netns body: %s\n", e.what());
      code = 1;
    }
    std::fflush(nullptr);
    _exit(code);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  if (code == 77) {
    r.why =
        "cannot create a private network namespace (unshare(CLONE_NEWNET) needs root or CAP_SYS_ADMIN); "
        "udpm:// tests run only inside one";
    return r;
  }
  if (code == 78) {
    r.why = "cannot set up loopback multicast in the namespace (the `ip` command from iproute2 is needed)";
    return r;
  }
  r.permitted = true;
  r.code = code;
  return r;
}

/// Starts a program (argv[0] a path), returning its pid (-1 on failure).
inline pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

/// Stops a spawned program with SIGINT and waits for it.
inline int stop(pid_t pid) {
  kill(pid, SIGINT);
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// A stand-in for the real-time runner: runs every frame of `em` at its frame rate on
/// CLOCK_MONOTONIC deadlines and hands each to `sink` (may be null) and to `pub` with
/// its timing (wake-up latency, computation time, overrun).
struct PacedStats {
  std::int64_t frames = 0, overruns = 0;
  double wall_s = 0;
};
inline PacedStats paced_run(hybridsim::Emulator& em, hybridsim::FrameSink* sink, hybridsim::LcmPublisher* pub,
                            std::vector<double>* compute_us = nullptr) {
  struct Capture final : hybridsim::FrameSink {
    hybridsim::FrameSink* next = nullptr;
    hybridsim::LcmPublisher* pub = nullptr;
    timespec started{};
    hybridsim::FrameTiming timing;
    std::vector<double>* compute = nullptr;
    void on_frame(const hybridsim::FrameRecord& r) override {
      if (next) next->on_frame(r);
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      timing.compute_us = (now.tv_sec - started.tv_sec) * 1e6 + (now.tv_nsec - started.tv_nsec) * 1e-3;
      timing.wall_time_ns = 0;
      hybridsim::FrameRecord timed = r;
      timed.timing = &timing;
      if (pub) pub->on_frame(timed);
      if (compute) {
        clock_gettime(CLOCK_MONOTONIC, &now);
        compute->push_back((now.tv_sec - started.tv_sec) * 1e6 + (now.tv_nsec - started.tv_nsec) * 1e-3);
      }
    }
  } cap;
  cap.next = sink;
  cap.pub = pub;
  cap.compute = compute_us;
  const std::int64_t frames = em.spec().frames();
  const long T_ns = static_cast<long>(em.spec().frame() * 1e9 + 0.5);
  PacedStats s;
  em.start();
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t n = 0; n < frames; ++n) {
    next.tv_nsec += T_ns;
    while (next.tv_nsec >= 1000000000L) next.tv_nsec -= 1000000000L, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    cap.started = now;
    cap.timing.wake_latency_us = (now.tv_sec - next.tv_sec) * 1e6 + (now.tv_nsec - next.tv_nsec) * 1e-3;
    cap.timing.overrun = cap.timing.wake_latency_us > em.spec().frame() * 1e6;
    s.overruns += cap.timing.overrun ? 1 : 0;
    em.step(&cap);
    ++s.frames;
  }
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace lcmtest
