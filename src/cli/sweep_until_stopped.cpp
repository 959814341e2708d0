#include "sweep_until_stopped.hpp"

#include <algorithm>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

namespace hybridsim::cli {

PartialSweep run_sweep_until(const SweepOptions& o, const std::atomic<bool>* stop) {
  struct Task {
    double zeta, aT;
    Mechanism m;
  };
  std::vector<Task> tasks;
  for (double z : o.zetas)
    for (double aT : o.aTs)
      for (Mechanism m : o.mechanisms) tasks.push_back({z, aT, m});
  std::vector<std::optional<SweepPoint>> out(tasks.size());
  unsigned n = o.threads ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  n = static_cast<unsigned>(std::min<std::size_t>(n, tasks.size()));
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex mu;
  std::exception_ptr error;
  auto stopped = [stop] { return stop && stop->load(std::memory_order_relaxed); };
  auto worker = [&] {
    for (;;) {
      if (stopped()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= tasks.size()) return;
      try {
        out[i] = sweep_point(tasks[i].zeta, tasks[i].aT, tasks[i].m, o);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        next = tasks.size();
        return;
      }
      std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (o.progress) o.progress(done, tasks.size());
    }
  };
  if (n <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < n; ++k) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);
  PartialSweep r;
  r.total = tasks.size();
  for (auto& p : out)
    if (p) r.points.push_back(std::move(*p));
  r.stopped = r.points.size() < r.total;
  return r;
}

}  // namespace hybridsim::cli
