// No allocation on the real-time threads after start: this test binary's operator new
// counts the allocations made on a thread that realtime_frames_on_this_thread() marks (the
// digital and the analog thread of a run, from before frame 0 to the end). Everywhere else
// (every other test in this binary) the replacement only forwards to malloc.
#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include <gtest/gtest.h>

#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/realtime/rt_thread_mark.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/telemetry/csv_writer.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"

namespace {
std::atomic<long> g_rt_allocations{0};

void* counted(std::size_t n) {
  if (hybridsim::realtime_frames_on_this_thread()) g_rt_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* counted_aligned(std::size_t n, std::align_val_t a) {
  if (hybridsim::realtime_frames_on_this_thread()) g_rt_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

using namespace hybridsim;

TEST(RealtimeNoAlloc, TheCounterSeesAnAllocationOnAMarkedThreadOnly) {
  const long before = g_rt_allocations.load();
  {
    auto* p = new std::string(100, 'x');
    delete p;
  }
  EXPECT_EQ(g_rt_allocations.load(), before);
  {
    const RealtimeFramesMark mark;
    auto* p = new std::string(100, 'x');
    delete p;
  }
  EXPECT_GE(g_rt_allocations.load(), before + 1);
}

// The run's frames on the digital and analog threads, with every sink of a CLI run (the
// measurement buffer, the CSV writer, the LCM publisher), allocate nothing.
void expect_no_allocation(SolverSpec::Integrator integ, bool update, double frame_s, double duration_s) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = frame_s;
  s.timing.duration_s = duration_s;
  s.update.enabled = update;
  s.solver.integrator = integ;
  Emulator em(s);
  ResponseRecorder response(em.spec());
  const std::string csv_path = ::testing::TempDir() + "/rt-no-alloc-" + std::to_string(::getpid()) + ".csv";
  CsvFrameWriter csv(csv_path, em);
  LcmSettings ls;
  ls.url = "memq://";
  ls.clock = Clock::Realtime;
  LcmPublisher lcm(ls, em, nlohmann::json::object());
  TeeSink sinks;
  sinks.add(&csv);
  sinks.add(&lcm);
  sinks.add(&response);
  RealtimeOptions o;
  o.lock_memory = false;
  const long before = g_rt_allocations.load();
  const RunStats r = run_realtime(em, &sinks, o);
  const long during = g_rt_allocations.load() - before;
  lcm.finish(nlohmann::json::object());
  EXPECT_TRUE(csv.close().ok());
  std::remove(csv_path.c_str());
  ASSERT_TRUE(r.completed) << r.error;
  EXPECT_EQ(r.frames, s.frames());
  EXPECT_EQ(during, 0) << "allocations on the real-time threads in " << r.frames << " frames";
  std::printf("  %s%s, T %g s: %lld frames, %ld allocations on the real-time threads\n", to_string(integ),
              update ? " update" : "", frame_s, static_cast<long long>(r.frames), during);
}

TEST(RealtimeNoAlloc, CvodeRunAllocatesNothingOnTheRealTimeThreads) {
  expect_no_allocation(SolverSpec::Integrator::Cvode, true, 1e-3, 1.0);
}

TEST(RealtimeNoAlloc, ExactRunAllocatesNothingOnTheRealTimeThreads) {
  expect_no_allocation(SolverSpec::Integrator::Exact, false, 0.5e-3, 1.0);
}

}  // namespace
