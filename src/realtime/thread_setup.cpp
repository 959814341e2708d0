#include "thread_setup.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace hybridsim::rt {

void setup_thread(const RealtimeOptions& o, bool digital, std::vector<std::string>& warnings, bool* fifo_ok,
                  bool* slack_ok, bool* cpu_ok) {
  const int cpu = digital ? o.cpu : o.analog_cpu;
  const char* cpu_flag = digital ? "--cpu" : "--analog-cpu";
  const char* thread_name = digital ? "digital" : "analog";
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);  // signals go to the calling thread
  if (o.min_timer_slack) {
    const bool ok = prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0;
    if (!ok)
      warnings.push_back(std::string("timer slack: PR_SET_TIMERSLACK failed (") + std::strerror(errno) + ")");
    if (slack_ok) *slack_ok = ok;
  }
  if (o.rt_priority > 0) {
    sched_param p{};
    // The analog thread one below the digital: sharing a CPU, the digital's wake-up
    // preempts the analog (which it waits for only at the latch, where it blocks).
    const int prio = digital ? o.rt_priority : std::max(1, o.rt_priority - 1);
    p.sched_priority = std::min(prio, sched_get_priority_max(SCHED_FIFO));
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (rc != 0)
      warnings.push_back("--rt-priority " + std::to_string(o.rt_priority) + ": SCHED_FIFO not permitted (" +
                         std::strerror(rc) + "); running SCHED_OTHER");
    if (fifo_ok) *fifo_ok = rc == 0;
  }
  if (cpu >= 0) {
    cpu_set_t cs;
    CPU_ZERO(&cs);
    CPU_SET(static_cast<unsigned>(cpu), &cs);
    const int rc = cpu < CPU_SETSIZE ? pthread_setaffinity_np(pthread_self(), sizeof cs, &cs) : EINVAL;
    if (rc != 0)
      warnings.push_back(std::string(cpu_flag) + " " + std::to_string(cpu) + ": cannot pin the " +
                         thread_name + " thread (" + std::strerror(rc) + "); running unpinned");
    if (cpu_ok) *cpu_ok = rc == 0;
  }
}

void wait_for_go(Shared& sh) {
  sh.ready.fetch_add(1, release);
  sh.start_futex.bump();
  while (!sh.go.load(acquire)) {
    const auto seen = sh.start_futex.read();
    if (sh.go.load(acquire)) break;
    sh.start_futex.wait(seen, mono_ns() + 1000000);
  }
}

}  // namespace hybridsim::rt
